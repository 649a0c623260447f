#include "arm_driver.hpp"

#include <cmath>
#include <string>

#include "seegrasp/core/error.hpp"

namespace seegrasp::eval::detail {

namespace {
constexpr double kFilterDt = 1e-3;  // s: the 1 kHz stage's cycle (libfranka's)
}

ArmDriver::ArmDriver(sim::World& world, const control::ControllerConfig& config, double latency_s)
    : world_(world), config_(config), filter_(config) {
  // Each physics step must span whole milliseconds of the 1 kHz loop (250 Hz: 4 ms).
  const double ms_per_step = 1000.0 / world.config().physics_rate_hz;
  if (std::abs(ms_per_step - std::round(ms_per_step)) > 1e-9 || ms_per_step < 1.0) {
    throw ConfigError("EpisodeRunner: physics_rate_hz = " +
                      std::to_string(world.config().physics_rate_hz) +
                      ": expected a rate that divides 1000 Hz (the 1 kHz command filter)");
  }
  ms_per_tick_ = static_cast<int>(std::lround(world.control_period() / kFilterDt));
  ms_per_substep_ = ms_per_tick_ / world.config().substeps_per_tick;
  latency_ms_ = std::lround(latency_s / kFilterDt);
}

ArmDriver::Period ArmDriver::run(const control::Command& command, Fingers fingers,
                                 const std::function<bool()>& after_step, Origin origin) {
  Period period;
  if (origin == Origin::Program) {
    in_flight_.clear();
    in_flight_.emplace_back(tick_ * ms_per_tick_, command);
  } else {
    in_flight_.emplace_back(tick_ * ms_per_tick_ + latency_ms_, command);
  }
  Eigen::Vector3d tick_sum = Eigen::Vector3d::Zero(), step_sum = Eigen::Vector3d::Zero();
  double yaw_sum = 0.0;  // rad/s, the step's milliseconds' yaw rates about the optical axis
  int ms = 0;
  for (int m = 0; m < ms_per_tick_; ++m) {
    const long now = tick_ * ms_per_tick_ + m;
    while (!in_flight_.empty() && in_flight_.front().first <= now) {
      available_ = in_flight_.front().second;
      in_flight_.pop_front();
    }
    // The rotation as the robot reports it now (libfranka: O_T_EE every millisecond).
    const Eigen::Matrix3d base_R_camera = world_.base_T_camera().linear();
    const control::FilteredCommand out = filter_.update(available_, base_R_camera, kFilterDt);
    peaks_.add(out.base_linear_velocity, kFilterDt);
    tick_sum += out.base_linear_velocity;
    step_sum += out.base_linear_velocity;
    yaw_sum += base_R_camera.col(2).dot(out.base_angular_velocity);
    ++ms;
    if (fingers == Fingers::Follow) {
      if (world_.physical()) {
        world_.move_gripper(out.gripper_width, config_.max_width_speed);
      } else {
        world_.set_finger_width(out.gripper_width);
      }
    }
    if ((m + 1) % ms_per_substep_ == 0) {
      // One physics step holds the mean of its milliseconds' outputs (base frame).
      world_.substep(step_sum / ms_per_substep_, sim::World::Frame::Base,
                     yaw_sum / ms_per_substep_);
      step_sum.setZero();
      yaw_sum = 0.0;
      if (after_step && after_step()) {
        period.stopped = true;
        break;
      }
    }
  }
  ++tick_;
  period.mean_velocity = tick_sum / ms;
  return period;
}

}  // namespace seegrasp::eval::detail
