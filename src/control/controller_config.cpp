#include "seegrasp/control/controller_config.hpp"

#include <cmath>
#include <sstream>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::control {

void ControllerConfig::validate() const {
  constexpr const char* where = "ControllerConfig";
  check::positive(where, "max_speed", max_speed);
  check::positive(where, "max_accel", max_accel);
  check::positive(where, "max_jerk", max_jerk);
  check::positive(where, "max_yaw_rate", max_yaw_rate);
  check::positive(where, "max_yaw_accel", max_yaw_accel);
  check::positive(where, "max_yaw_jerk", max_yaw_jerk);
  check::non_negative(where, "stop_yaw_rate", stop_yaw_rate);
  if (!(stop_yaw_rate < max_yaw_rate)) {
    check::fail(where, "stop_yaw_rate", stop_yaw_rate, "a number < max_yaw_rate");
  }
  check::non_negative(where, "stop_speed", stop_speed);
  // A threshold at or above the speed limit would declare convergence on the first tick.
  if (!(stop_speed < max_speed)) {
    check::fail(where, "stop_speed", stop_speed, "a number < max_speed");
  }
  // Unset: the model's value, resolved by the Controller (which then checks object_width again).
  if (max_width) {
    check::positive(where, "max_width", *max_width);
    check::in_range(where, "object_width", object_width, 0.0, *max_width);
  } else {
    check::non_negative(where, "object_width", object_width);
  }
  check::positive(where, "max_width_speed", max_width_speed);
  check::positive(where, "period_s", period_s);
  check::non_negative(where, "stale_after_s", stale_after_s);
  // Shorter than one period would call every command stale before the next one can arrive.
  if (stale_after_s != 0.0 && !(stale_after_s > period_s)) {
    check::fail(where, "stale_after_s", stale_after_s, "0 (disabled) or a number > period_s");
  }
  if (camera_fov_deg && !(std::isfinite(*camera_fov_deg) && *camera_fov_deg > 0.0 &&
                          *camera_fov_deg < 180.0)) {
    check::fail(where, "camera_fov_deg", *camera_fov_deg, "unset (the model's) or degrees in (0, 180)");
  }
  if (inference_threads < 0 || inference_threads > 256) {
    check::fail(where, "inference_threads", inference_threads, "an integer in [0, 256] (0 = all cores)");
  }
}

std::string ControllerConfig::to_string() const {
  std::ostringstream out;
  const auto optional = [&](const std::optional<double>& v, const char* unset) {
    if (v) {
      out << *v;
    } else {
      out << unset;
    }
  };
  out << "max_speed=" << max_speed << " max_accel=" << max_accel << " max_jerk=" << max_jerk
      << " max_yaw_rate=" << max_yaw_rate << " max_yaw_accel=" << max_yaw_accel
      << " max_yaw_jerk=" << max_yaw_jerk << " stop_yaw_rate=" << stop_yaw_rate
      << " stop_speed=" << stop_speed << " object_width=" << object_width << " max_width=";
  optional(max_width, "model");
  out << " max_width_speed=" << max_width_speed << " stale_after_s=" << stale_after_s
      << " period_s=" << period_s << " camera_fov_deg=";
  optional(camera_fov_deg, "model");
  out << " inference_threads=" << inference_threads
      << " head_precision=" << nn::head_precision_name(head_precision);
  return out.str();
}

}  // namespace seegrasp::control
