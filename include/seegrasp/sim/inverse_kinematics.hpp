#pragma once
// Inverse kinematics for placing the arm: find joint positions that put a link (the camera or
// the TCP) at a pose, starting from a seed. Damped least squares with a line search, joint
// limits enforced at every iteration (joints at a limit that push outward are frozen), and the
// arm's redundancy used to stay away from the limits (a joint-centring term in the null space,
// faded out near convergence). If the seed does not converge, up to `restarts` further attempts
// start from the seed perturbed with a seeded generator (deterministic).
//
// The expert uses it to place the camera at start points on rings around the ball, looking
// along the ball's axis (camera_pose_looking_along in camera.hpp builds such poses).
//
// Deterministic; the result depends on the seed (a redundant arm has many solutions: the one
// found stays near the seed). Threading: reentrant, give each thread its own workspace.
#include <Eigen/Geometry>
#include <cstdint>

#include "seegrasp/sim/kinematics.hpp"

namespace seegrasp::sim {

struct IkConfig {
  int max_iterations = 200;             // >= 1
  double position_tolerance = 1e-6;     // m, success threshold on |p - p_target|
  double orientation_tolerance = 1e-5;  // rad, success threshold on the rotation angle error
  double damping = 1e-3;                // initial damping lambda (m or rad), > 0; adapted
  double max_step = 0.3;                // rad (or m), largest joint change per iteration, > 0
  double limit_margin = 1e-4;           // rad (or m), the solution keeps this far from limits
  bool orientation = true;              // false: position only (orientation left free)
  double centering_gain = 0.1;          // null-space pull toward mid-range per iteration, >= 0
  int restarts = 8;                     // extra attempts from perturbed seeds, >= 0
  double restart_spread = 0.6;          // rad (or m), half-width of the seed perturbation, > 0
  std::uint64_t restart_seed = 1;       // seeds the perturbations (seegrasp::Rng)
  // Throws ConfigError naming the field.
  void validate() const;
};

struct IkResult {
  bool success = false;          // both tolerances met within the limits
  JointVector q;                 // the best configuration found (within the limits), rad or m
  int iterations = 0;            // over all attempts
  int attempts = 0;              // 1 + restarts used
  double position_error = 0;     // m, at q
  double orientation_error = 0;  // rad, at q (0 when orientation is off)
};

// Places `link` (its frame origin) at `target` (base frame). `seed` (size dof) is clamped into
// the limits first. Never throws on failure to converge (success = false); throws ConfigError for
// a bad config, a bad link index, a seed of the wrong size or non-finite, or a non-finite target.
// `workspace` may be null (one is made: allocates).
IkResult solve_ik(const Kinematics& kinematics, int link, const Eigen::Isometry3d& target,
                  const JointVectorRef& seed, const IkConfig& config = {},
                  KinematicState* workspace = nullptr);

}  // namespace seegrasp::sim
