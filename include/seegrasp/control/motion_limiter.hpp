#pragma once
// A velocity limiter with speed, acceleration and jerk bounds on whole vectors, the core of both
// the 25 Hz Controller and the 1 kHz CommandFilter.
//
// What it guarantees. Let v_k be the velocity after step k (v_0 = 0, at rest), dt_k that step's
// time step, a_k = (v_k - v_{k-1}) / dt_k the step's mean acceleration (a_0 = 0). Then for every
// accepted step, up to floating-point rounding:
//     |v_k| <= max_speed,   |a_k| <= max_accel,   |a_k - a_{k-1}| <= max_jerk * dt_k
// (Euclidean norms, so the bounds hold in any frame), whatever the targets and time steps are.
// These are exactly the quantities the tests measure (tests/control/).
//
// How. The target is saturated to max_speed (direction kept, as ViSP's saturateVelocities). The
// acceleration is steered toward the target with the largest magnitude that can still be brought
// back to zero at max_jerk before the velocity reaches the target (so a 1-D approach never
// overshoots, for any sequence of time steps), then clamped to the jerk and acceleration balls.
// Speed is kept by an invariant rather than a clip (a clip would break the jerk bound): both v
// and the point v + a |a| / (2 max_jerk), where braking at full jerk would take it, stay inside
// the speed ball. Braking at full jerk always keeps the invariant, so a feasible step always
// exists; when the preferred step would break it, the step closest to it on the segment toward
// braking is taken (a fixed 24-step bisection: O(1), no allocation, no branches on data size).
//
// Threading: not thread-safe; one limiter per control loop.
#include <Eigen/Core>
#include <cstdint>

namespace seegrasp::control {

struct MotionLimits {
  double max_speed = 0.25;  // m/s, > 0
  double max_accel = 2.0;   // m/s^2, > 0
  double max_jerk = 50.0;   // m/s^3, > 0
  // Throws ConfigError naming the field (each must be finite and > 0).
  void validate() const;
};

// The outcome of one step (ros2_control's limiters say whether they changed the command).
enum class LimitResult : std::uint8_t {
  Reached,  // the output equals the target
  Limited,  // the limits changed it (saturated, or still on the way)
  Refused,  // dt not finite and > 0, or a non-finite target: the state was left unchanged
};

// Scales `v` down to norm `max_norm` if it is longer (direction kept). Returns whether it did.
// A non-finite `v` is left as it is and false is returned; callers check finiteness first.
bool saturate(Eigen::Vector3d& v, double max_norm) noexcept;

class MotionLimiter {
 public:
  // Starts at rest. Throws ConfigError if the limits do not validate.
  explicit MotionLimiter(const MotionLimits& limits = {});

  // Advances by `dt` seconds toward `target` (m/s). Allocates nothing.
  LimitResult step(const Eigen::Vector3d& target, double dt) noexcept;

  const Eigen::Vector3d& velocity() const { return velocity_; }          // m/s
  const Eigen::Vector3d& acceleration() const { return acceleration_; }  // m/s^2, last step's mean
  // Velocity and acceleration both exactly zero (a ramp to zero ends here exactly, not
  // asymptotically).
  bool at_rest() const noexcept;
  // Back to rest (v = a = 0). A reset while moving is a jump: call it when the arm is at rest.
  void reset() noexcept;
  const MotionLimits& limits() const { return limits_; }

 private:
  bool keeps_invariant(const Eigen::Vector3d& accel, double dt) const;

  MotionLimits limits_;
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_ = Eigen::Vector3d::Zero();
};

}  // namespace seegrasp::control
