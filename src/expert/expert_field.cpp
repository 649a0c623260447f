#include "seegrasp/expert/expert_field.hpp"

#include <algorithm>
#include <cmath>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/smoothstep.hpp"

namespace seegrasp::expert {

void ExpertFieldConfig::validate() const {
  constexpr const char* where = "ExpertFieldConfig";
  check::positive(where, "reference_radius", reference_radius);
  check::positive(where, "deceleration", deceleration);
  check::positive(where, "final_gain", final_gain);
  check::positive(where, "max_speed", max_speed);
  check::positive(where, "close_time", close_time);
  check::non_negative(where, "close_end_distance", close_end_distance);
  // Beyond 2/period a sampled proportional loop diverges; 50/s is that bound at 25 Hz.
  if (final_gain >= 50.0) check::fail(where, "final_gain", final_gain, "< 50 1/s (2 / 0.04 s)");
  // At 2 and above the aim can turn away from the goal (below the cone, beside it).
  if (!(std::isfinite(funnel_slope) && funnel_slope >= 0.0 && funnel_slope < 2.0)) {
    check::fail(where, "funnel_slope", funnel_slope, "a number in [0, 2)");
  }
}

double ExpertFieldConfig::closed_distance() const {
  return std::max(close_end_distance, tail_distance());
}

namespace {

// The speed profile before the cap: Eq. 2's sqrt(2 a d), the proportional tail below d_c.
double uncapped_speed(const ExpertFieldConfig& config, double d_ref) {
  const double d = std::max(d_ref, 0.0);
  return std::min(std::sqrt(2.0 * config.deceleration * d), config.final_gain * d);
}

// The field's velocity towards `camera_p_goal` (the straight line, or the funnel).
Eigen::Vector3d field_velocity(const ExpertFieldConfig& config, const Eigen::Vector3d& camera_p_goal,
                               double radius) {
  const double d = camera_p_goal.norm();
  if (!(d > 0.0)) return Eigen::Vector3d::Zero();
  const double d_ref = d * config.reference_radius / radius;
  if (config.funnel_slope == 0.0) {
    return camera_p_goal * (std::min(config.max_speed, uncapped_speed(config, d_ref)) / d);
  }
  Eigen::Vector3d aim = camera_p_goal;
  aim.z() -= config.funnel_slope * camera_p_goal.head<2>().norm();
  const Eigen::Vector3d direction = aim.normalized();
  // The speed along the bent path is raised by 1 / cos(angle to the goal), so the distance to
  // the goal still falls as Eq. 2 says (its rate is the straight field's speed) and the width
  // stays linear in time (Eq. 3); the cap still holds. cos > 0 for any slope < 2: even below
  // the cone the field closes in on the goal.
  const double cos_to_goal = direction.dot(camera_p_goal) / d;
  const double speed =
      std::min(config.max_speed, uncapped_speed(config, d_ref) / std::max(cos_to_goal, 0.25));
  return direction * speed;
}

}  // namespace

double expert_speed(const ExpertFieldConfig& config, double d_ref) {
  return std::min(config.max_speed, uncapped_speed(config, d_ref));
}

double quadratic_time_to_go(const ExpertFieldConfig& config, double d_ref) {
  return std::sqrt(2.0 * std::max(d_ref, 0.0) / config.deceleration);
}

double expert_width_fraction(const ExpertFieldConfig& config, double d_ref) {
  const double end = quadratic_time_to_go(config, config.closed_distance());
  const double t = quadratic_time_to_go(config, d_ref);
  return std::clamp((t - end) / config.close_time, 0.0, 1.0);
}

ExpertCommand expert_command(const ExpertFieldConfig& config, const Eigen::Vector3d& camera_p_goal,
                             double radius, const TopPass& top) {
  if (!camera_p_goal.allFinite()) {
    throw ConfigError("expert_command: camera_p_goal is not finite: expected metres");
  }
  check::positive("expert_command", "radius", radius);
  if (!(top.height >= 0.0) || (top.height > 0.0 && !(top.slack > 0.0))) {
    throw ConfigError("expert_command: top: expected height >= 0 and, with a height, slack > 0");
  }
  const double d = camera_p_goal.norm();
  ExpertCommand command;
  // The width closes by the distance to the goal itself (Eq. 3).
  command.width_fraction = expert_width_fraction(config, d * config.reference_radius / radius);
  // Past a full-width top the motion heads for the goal raised above the top while the hand is
  // off its axis: at that height the field's own tail centres it (gain final_gain, no overshoot),
  // and the raised goal comes down as the lateral error falls within the slack.
  Eigen::Vector3d aim_goal = camera_p_goal;
  if (top.height > 0.0) {
    aim_goal.z() -=
        top.height * smoothstep(camera_p_goal.head<2>().norm(), 0.5 * top.slack, top.slack);
  }
  command.velocity = field_velocity(config, aim_goal, radius);
  return command;
}

PaperLiteralExpert::PaperLiteralExpert(const Eigen::Vector3d& start_p_goal, double duration)
    : start_p_goal_(start_p_goal), duration_(duration) {
  if (!start_p_goal.allFinite()) {
    throw ConfigError("PaperLiteralExpert: start_p_goal is not finite");
  }
  check::positive("PaperLiteralExpert", "duration", duration);
}

ExpertCommand PaperLiteralExpert::command(double t) const {
  // p(t) = p* + (p0 - p*)(1 - t/T)^2, so the remaining displacement is (p* - p0)(1 - t/T)^2 and
  // the velocity is 2 (p* - p0)(1 - t/T) / T.
  ExpertCommand command;
  const double s = std::clamp(1.0 - t / duration_, 0.0, 1.0);
  command.velocity = start_p_goal_ * (2.0 * s / duration_);
  command.width_fraction = s;  // Eq. 3: linear in time over the whole demonstration
  return command;
}

}  // namespace seegrasp::expert
