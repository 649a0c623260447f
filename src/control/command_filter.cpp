#include "seegrasp/control/command_filter.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::control {

namespace {

// libfranka's cycle; used to integrate a ramp to zero when the given dt is unusable.
constexpr double kFallbackDt = 1e-3;
constexpr double kOrthonormalTolerance = 1e-3;

MotionLimits limits_of(const ControllerConfig& config) {
  config.validate();
  return MotionLimits{config.max_speed, config.max_accel, config.max_jerk};
}

MotionLimits yaw_limits_of(const ControllerConfig& config) {
  return MotionLimits{config.max_yaw_rate, config.max_yaw_accel, config.max_yaw_jerk};
}

bool is_rotation(const Eigen::Matrix3d& r) {
  if (!r.allFinite()) return false;
  const Eigen::Matrix3d residual = r.transpose() * r - Eigen::Matrix3d::Identity();
  // A reflection (det -1) is orthonormal too but would mirror the motion.
  return residual.cwiseAbs().maxCoeff() <= kOrthonormalTolerance && r.determinant() > 0.0;
}

}  // namespace

namespace {

double resolved_max_width(const ControllerConfig& config) {
  // It reports the open width before the first command; guessing there would move the gripper.
  if (!config.max_width) {
    throw ConfigError(
        "ControllerConfig.max_width is unset: the CommandFilter needs the gripper's opening in "
        "m, and \"unset\" means \"the model's\", which only the Controller knows; build the "
        "filter from Controller::config()");
  }
  return *config.max_width;
}

}  // namespace

CommandFilter::CommandFilter(const ControllerConfig& config)
    : config_(config),
      limiter_(limits_of(config)),
      yaw_limiter_(yaw_limits_of(config)),
      width_(resolved_max_width(config)) {
  output_.gripper_width = width_;
}

void CommandFilter::reset() noexcept {
  limiter_.reset();
  yaw_limiter_.reset();
  output_ = FilteredCommand{};
  output_.gripper_width = width_ = *config_.max_width;
  sequence_ = 0;
  now_ = received_at_ = ramp_elapsed_ = 0.0;
  ramp_from_.setZero();
  ramp_to_.setZero();
  yaw_from_ = yaw_to_ = 0.0;
}

FilteredCommand CommandFilter::update(const Command& latest, const Eigen::Matrix3d& base_R_camera,
                                      double dt) noexcept {
  // libfranka's first call of a motion has a zero period: nothing has elapsed, hold.
  if (dt == 0.0) return output_;
  const bool dt_ok = dt > 0.0 && std::isfinite(dt);
  const double h = dt_ok ? dt : kFallbackDt;
  now_ += h;

  const bool rotation_ok = is_rotation(base_R_camera);
  if (rotation_ok) last_base_R_camera_ = base_R_camera;
  const bool command_ok = latest.camera_linear_velocity.allFinite() &&
                          std::isfinite(latest.camera_yaw_rate) &&
                          std::isfinite(latest.gripper_width);

  if (latest.sequence != 0 && latest.sequence != sequence_ && command_ok) {
    // A new command: ramp from what is being sent (in the camera frame) to it, so neither a late
    // command nor a resumed one makes the target jump.
    sequence_ = latest.sequence;
    received_at_ = now_;
    ramp_from_ = last_base_R_camera_.transpose() * limiter_.velocity();
    ramp_to_ = latest.camera_linear_velocity;
    // The yaw rate being sent, read back about the optical axis it was sent about.
    yaw_from_ = last_base_R_camera_.col(2).dot(yaw_limiter_.velocity());
    yaw_to_ = latest.camera_yaw_rate;
    ramp_elapsed_ = 0.0;
  }
  if (command_ok && latest.sequence != 0) width_ = latest.gripper_width;

  Status status = latest.status;
  const char* reason = latest.reason;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Eigen::Vector3d yaw_target = Eigen::Vector3d::Zero();
  if (!dt_ok) {
    status = Status::Fault;
    reason = "time step not finite or negative";
  } else if (!command_ok) {
    status = Status::Fault;
    reason = "command not finite";
  } else if (sequence_ == 0) {
    status = Status::NoTarget;
    reason = "no command yet";
  } else if (config_.stale_after_s > 0.0 && now_ - received_at_ > config_.stale_after_s) {
    status = Status::Fault;
    reason = "stale command";
  } else if (!rotation_ok) {
    status = Status::Fault;
    reason = "rotation not finite or not orthonormal";
  } else if (latest.status != Status::Approaching) {
    // Every other status means "stop": brake now with the filter's own limits rather than
    // interpolating the controller's 25 Hz ramp, which would add a period of lag to the stop.
    ramp_elapsed_ += h;
  } else {
    ramp_elapsed_ += h;
    const double s = std::min(1.0, ramp_elapsed_ / config_.period_s);
    target = base_R_camera * (ramp_from_ + s * (ramp_to_ - ramp_from_));
    yaw_target = base_R_camera.col(2) * (yaw_from_ + s * (yaw_to_ - yaw_from_));
  }

  const LimitResult result = limiter_.step(target, h);
  const LimitResult yaw_result = yaw_limiter_.step(yaw_target, h);
  output_.base_linear_velocity = limiter_.velocity();
  output_.base_angular_velocity = yaw_limiter_.velocity();
  output_.gripper_width = width_;
  output_.status = status;
  output_.reason = reason;
  output_.limited = result != LimitResult::Reached || yaw_result != LimitResult::Reached;
  output_.at_rest = limiter_.at_rest() && yaw_limiter_.at_rest();
  return output_;
}

}  // namespace seegrasp::control
