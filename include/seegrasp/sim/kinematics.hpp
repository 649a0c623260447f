#pragma once
// Forward kinematics and Jacobians of a robot description, in our own Eigen code.
//
// The model (Kinematics) is built once from a RobotDescription and a tip link; the degrees of
// freedom are the movable joints on the path from the root link to the tip, root first (the
// Panda's 7 arm joints for tip "panda_camera" or "panda_hand_tcp"). Every link of the tree gets
// a pose: links off the chain (the fingers) use joint positions stored in the state
// (set_off_chain_position; default 0 clamped into the joint's limits), mimic joints follow their
// leader.
//
// Frames and units: poses are in the base frame (the root link's frame), metres; Jacobians map
// joint velocities (rad/s, m/s) to the twist [v; w] of a point of a link, both in the base frame
// (m/s, rad/s). Joint vectors are radians/metres in DOF order.
//
// Threading: a Kinematics is immutable and may be shared; each thread uses its own
// KinematicState. forward() and jacobian() allocate nothing.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "seegrasp/sim/robot_description.hpp"

namespace seegrasp::sim {

// Chains longer than this are rejected; the bound lets joint vectors and Jacobians live on the
// stack (no allocation in the control tick).
inline constexpr int kMaxDof = 12;
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxDof>;
using JointVectorRef = Eigen::Ref<const Eigen::VectorXd>;  // accepts VectorXd and JointVector

// Per-thread data of forward kinematics.
struct KinematicState {
  std::vector<Eigen::Isometry3d> base_T_link;  // index = link index
  std::vector<double> joint_positions;         // rad or m, index = joint index (fixed: 0)
};

class Kinematics {
 public:
  // Throws ConfigError if `tip_link` is unknown, the chain has more than kMaxDof movable joints,
  // or a joint on the chain is a mimic joint.
  Kinematics(std::shared_ptr<const RobotDescription> description, std::string_view tip_link);
  Kinematics(const RobotDescription& description, std::string_view tip_link);

  const RobotDescription& description() const { return *description_; }
  int dof() const { return static_cast<int>(dof_joints_.size()); }
  int tip_link() const { return tip_link_; }
  int dof_joint(int i) const { return dof_joints_.at(i); }           // joint index of DOF i
  int joint_dof(int joint) const { return joint_dof_.at(joint); }    // DOF of a joint, or -1
  const JointVector& lower() const { return lower_; }                // rad or m
  const JointVector& upper() const { return upper_; }                // rad or m
  const JointVector& max_velocity() const { return max_velocity_; }  // rad/s or m/s

  // Name lookups; throw ConfigError naming the unknown link.
  int link_index(std::string_view name) const { return description_->link_index(name); }

  // A state sized for this model, with off-chain joints at their defaults.
  KinematicState make_state() const;

  // Computes every link pose for the DOF positions `q` (size dof()). Throws ConfigError if q has
  // the wrong size or a non-finite entry. Positions outside the limits are used as given.
  void forward(const JointVectorRef& q, KinematicState& state) const;

  // Sets the position of a movable joint that is not a DOF (a finger); used by the next
  // forward(). Throws ConfigError for a DOF joint, a fixed or mimic joint, or a non-finite value.
  void set_off_chain_position(KinematicState& state, int joint, double position) const;

  // The DOF positions held in `state` (those of the last forward()).
  JointVector positions(const KinematicState& state) const;

  // base_T_link: the pose of a link in the base frame, from the last forward(). Throws
  // ConfigError for a bad index.
  const Eigen::Isometry3d& base_T_link(const KinematicState& state, int link) const;

  // Geometric Jacobian (6 x dof, base frame, rows [v; w]) of the point `link_p_point` (m, link
  // frame) of `link`, at the state of the last forward(). Columns of DOFs that do not move the
  // link are zero. Allocates nothing. Throws ConfigError for a bad link index.
  void jacobian(const KinematicState& state, int link, const Eigen::Vector3d& link_p_point,
                Jacobian& out) const;
  Jacobian jacobian(const KinematicState& state, int link,
                    const Eigen::Vector3d& link_p_point = Eigen::Vector3d::Zero()) const;

  // q clamped into [lower, upper]; true if q lies within the limits grown by `tolerance`.
  JointVector clamp_to_limits(const JointVectorRef& q) const;
  bool within_limits(const JointVectorRef& q, double tolerance = 0.0) const;

  // Throws ConfigError unless q has dof() finite entries; `what` names the argument.
  void check_positions(const JointVectorRef& q, std::string_view what) const;

 private:
  std::shared_ptr<const RobotDescription> description_;
  int tip_link_ = 0;
  std::vector<int> dof_joints_;
  std::vector<int> joint_dof_;
  std::vector<std::uint32_t> link_dof_mask_;  // bit i: DOF i moves this link
  std::vector<bool> axis_is_z_;               // fast path for the common +z axis
  JointVector lower_, upper_, max_velocity_;
};

}  // namespace seegrasp::sim
