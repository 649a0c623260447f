#pragma once
// The 1 kHz stage for libfranka-style loops. The network runs at ~25 Hz in its own thread; the
// robot wants a new Cartesian velocity every millisecond, continuous in velocity, acceleration
// and jerk. Each millisecond this filter takes the latest 25 Hz Command and the current rotation
// of the camera frame in the robot's base frame, and returns the base-frame velocity to
// send:
//
//   new command (its sequence number changed)
//     -> linear interpolation in the camera frame, from the velocity being sent to the command's,
//        over one ControllerConfig::period_s (so the steps of a 25 Hz signal become ramps)
//     -> rotated into the base frame with base_R_camera
//     -> MotionLimiter: |v| <= max_speed, |a| <= max_accel, |jerk| <= max_jerk, measured on the
//        1 kHz output itself (see motion_limiter.hpp for the exact definitions)
//
// The yaw rate goes the same way beside it: interpolated over a period, turned into the base
// frame's angular velocity base_R_camera * (0, 0, yaw rate), and limited by a second limiter with
// max_yaw_rate, max_yaw_accel and max_yaw_jerk. Together they are the twist to send
// (docs/integration.md: with libfranka, O_T_EE's rotation times EE_R_camera).
//
// A command whose status is not Approaching (Converged, NoTarget, Fault) means "stop": the filter
// brakes toward zero at once, with its own limits, instead of interpolating the controller's
// 25 Hz ramp (which would add a period to the stopping distance).
//
// Lag: about half a period on average (the interpolation) plus the limiter's own, up to
// max_accel / max_jerk at full acceleration: with the defaults 20 + 40 ms at most.
//
// Faults ramp both to zero (never jump): no command yet (sequence 0, reported as NoTarget), a command
// with non-finite values, a stale command (none new for stale_after_s > 0 seconds; the filter
// resumes when one arrives), a rotation that is not finite or not orthonormal (|R^T R - I| per
// entry > 1e-3), and a time step that is negative or not finite (integrated with 1 ms then).
// dt == 0, which libfranka passes on the first call of a motion, holds the current output.
//
// Cost: O(1), allocates nothing, takes no lock, never throws after construction (a few
// hundred ns; bench/control_benchmark.cpp measures it).
// Threading: one filter per control loop; not thread-safe.
#include <Eigen/Core>
#include <cstdint>

#include "seegrasp/control/command.hpp"
#include "seegrasp/control/controller_config.hpp"
#include "seegrasp/control/motion_limiter.hpp"

namespace seegrasp::control {

struct FilteredCommand {
  Eigen::Vector3d base_linear_velocity = Eigen::Vector3d::Zero();  // m/s, robot base frame (O)
  // rad/s, robot base frame: the camera's yaw rate about its optical axis, as a rotation vector
  // rate (base_R_camera's z column times the yaw rate, limited).
  Eigen::Vector3d base_angular_velocity = Eigen::Vector3d::Zero();
  double gripper_width = 0.0;             // m: the latest command's (already rate-limited at 25 Hz)
  Status status = Status::NoTarget;       // the command's, or Fault when the filter rejects it
  const char* reason = "no command yet";  // short static text
  bool limited = false;  // the limits changed the interpolated target this step (either channel)
  // Linear and angular velocity and acceleration exactly zero (e.g. to end a motion).
  bool at_rest = true;
};

class CommandFilter {
 public:
  // Uses max_speed, max_accel, max_jerk, stale_after_s, period_s and max_width (the width
  // reported before the first command): pass Controller::config(), whose max_width is the
  // model's. Throws ConfigError if `config` does not validate or its max_width is unset.
  explicit CommandFilter(const ControllerConfig& config);

  // One 1 kHz step. `latest`: the newest 25 Hz command (camera-frame velocity), e.g.
  // AsyncController::latest(). `base_R_camera`: rotation of the camera frame in the base frame
  // (columns are the camera axes in base coordinates), so v_base = base_R_camera * v_camera;
  // with libfranka it is O_T_EE's rotation times the hand-eye rotation EE_R_camera. `dt`:
  // seconds since the previous call (libfranka's period.toSec()). Allocates nothing.
  FilteredCommand update(const Command& latest, const Eigen::Matrix3d& base_R_camera,
                         double dt) noexcept;

  // Back to rest with no command (call with the arm at rest).
  void reset() noexcept;

  const FilteredCommand& last() const { return output_; }
  const ControllerConfig& config() const { return config_; }

 private:
  ControllerConfig config_;
  MotionLimiter limiter_;
  MotionLimiter yaw_limiter_;  // on the base-frame angular velocity
  FilteredCommand output_;
  std::uint64_t sequence_ = 0;                           // of the last command taken in
  double now_ = 0.0;                                     // s since construction (sum of dts)
  double received_at_ = 0.0;                             // s, when that command arrived
  Eigen::Vector3d ramp_from_ = Eigen::Vector3d::Zero();  // m/s, camera frame
  Eigen::Vector3d ramp_to_ = Eigen::Vector3d::Zero();    // m/s, camera frame
  double yaw_from_ = 0.0, yaw_to_ = 0.0;                 // rad/s, about the optical axis
  double ramp_elapsed_ = 0.0;                            // s since the ramp began
  Eigen::Matrix3d last_base_R_camera_ = Eigen::Matrix3d::Identity();
  double width_;  // m, last finite width
};

}  // namespace seegrasp::control
