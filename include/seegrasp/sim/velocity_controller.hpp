#pragma once
// The Cartesian velocity controller: a commanded linear velocity of the tool (camera) frame,
// expressed in that frame, with zero angular velocity (the camera keeps its orientation), turned
// into joint velocities. This is what a real Franka's Cartesian-velocity interface does for the
// policy's [vx, vy, vz] output.
//
//   twist in tool frame x = [v_tool; w], w = w_ff + orientation_gain * log(R^T R_hold) (the
//   second term 0 if no hold; w_ff the commanded angular velocity, 0 unless the tool turns)
//   J_tool = blockdiag(R^T, R^T) J_base
//   qd = J^T (J J^T + lambda^2 I)^-1 x   (damped least squares; lambda > 0 only near singularity:
//        lambda^2 = max_damping^2 (1 - (s_min / singular_value_threshold)^2) when s_min is below
//        the threshold, s_min the smallest singular value)
//   each joint's admissible interval (joint_velocity_bounds): the velocity limit, the speed from
//   which it can still stop before (limit - position_margin) at limit_deceleration, and no
//   crossing of that point within `horizon`; joints that would leave it are frozen at the bound
//   and the task re-solved with the others (so the direction is kept where the remaining joints
//   can do it);
//   finally the whole vector is scaled by one factor <= 1 so every |qd_i| <= velocity limit
//   (scaling keeps the Cartesian direction).
// The result is always finite: non-finite intermediate values give zero velocities.
//
// Units: m/s for v_tool, rad/s (or m/s) for joint velocities, s for the horizon.
// Threading: const and reentrant; allocates nothing.
#include <Eigen/Core>

#include "seegrasp/sim/kinematics.hpp"

namespace seegrasp::sim {

struct VelocityControllerConfig {
  double singular_value_threshold = 0.04;  // m/rad: damping starts below this singular value, > 0
  double max_damping = 0.04;               // lambda at a singular value of 0, > 0
  double velocity_limit_scale = 1.0;       // fraction of the URDF velocity limits, in (0, 1]
  double position_margin = 0.02;           // rad (or m) kept from every position limit, >= 0
  double orientation_gain = 2.0;           // 1/s, pull back to the held orientation, >= 0
  // rad/s^2 (or m/s^2): braking toward a position limit starts where a joint at this
  // deceleration would just stop at (limit - margin). Torque-limited motors cannot stop a joint
  // instantly; the Panda's own joint acceleration limits are 7.5-20 rad/s^2. > 0.
  double limit_deceleration = 5.0;
  // Throws ConfigError naming the field.
  void validate() const;
};

struct VelocityCommand {
  JointVector joint_velocities;     // rad/s (or m/s), DOF order; always finite
  double scale = 1.0;               // the uniform factor applied for velocity limits, (0, 1]
  int frozen_joints = 0;            // joints held at a position-limit bound
  double min_singular_value = 0.0;  // of the tool Jacobian (before freezing)
  bool damped = false;              // the singularity damping was active
  bool fault = false;               // a non-finite value appeared; joint_velocities are zero
};

// The admissible velocity interval [lo_i, hi_i] of every DOF at positions q (rad/s or m/s): see
// the file comment. If q_i is already past (limit - margin) the interval only allows motion back.
// Allocates nothing; `config` must be valid, `horizon` > 0.
void joint_velocity_bounds(const Kinematics& kinematics, const JointVectorRef& q,
                           const VelocityControllerConfig& config, double horizon, JointVector& lo,
                           JointVector& hi);

class CartesianVelocityController {
 public:
  // `tool_link`: the controlled frame (the camera). Keeps its own copy of the (cheap, shared)
  // model. Throws ConfigError for a bad link index or config.
  CartesianVelocityController(const Kinematics& kinematics, int tool_link,
                              const VelocityControllerConfig& config = {});

  // `state` must hold forward(q) for the current q. `tool_velocity`: m/s, tool frame.
  // `base_R_hold`: the tool rotation to keep (nullptr: feed-forward w = 0 only).
  // `horizon`: s, how long the result will be applied (for the position-limit braking), > 0.
  // `tool_angular_velocity`: rad/s, tool frame, fed forward on top of the pull to base_R_hold
  // (a caller turning the tool turns base_R_hold with it).
  // Throws ConfigError for a non-finite velocity or a bad horizon; never for singular poses.
  VelocityCommand solve(const KinematicState& state, const Eigen::Vector3d& tool_velocity,
                        const Eigen::Matrix3d* base_R_hold, double horizon,
                        const Eigen::Vector3d& tool_angular_velocity = Eigen::Vector3d::Zero()) const;

  const VelocityControllerConfig& config() const { return config_; }
  int tool_link() const { return tool_link_; }

 private:
  Kinematics kinematics_;
  int tool_link_;
  VelocityControllerConfig config_;
};

}  // namespace seegrasp::sim
