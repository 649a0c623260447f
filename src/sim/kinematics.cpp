#include "seegrasp/sim/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

namespace {

// The joint's motion for position `value`, applied after its fixed origin.
inline void apply_motion(const Joint& joint, bool axis_is_z, double value, Eigen::Isometry3d& t) {
  switch (joint.type) {
    case JointType::Revolute:
    case JointType::Continuous: {
      if (axis_is_z) {
        // Right-multiplying by Rz(value) only mixes the first two columns.
        const double c = std::cos(value), s = std::sin(value);
        const Eigen::Vector3d x = t.linear().col(0), y = t.linear().col(1);
        t.linear().col(0) = c * x + s * y;
        t.linear().col(1) = c * y - s * x;
      } else {
        t.linear() = t.linear() * Eigen::AngleAxisd(value, joint.axis).toRotationMatrix();
      }
      break;
    }
    case JointType::Prismatic:
      t.translation() += t.linear() * (joint.axis * value);
      break;
    case JointType::Fixed:
      break;
  }
}

}  // namespace

Kinematics::Kinematics(const RobotDescription& description, std::string_view tip_link)
    : Kinematics(std::make_shared<const RobotDescription>(description), tip_link) {}

Kinematics::Kinematics(std::shared_ptr<const RobotDescription> description,
                       std::string_view tip_link)
    : description_(std::move(description)) {
  if (!description_) throw ConfigError("Kinematics: description is null");
  const RobotDescription& d = *description_;
  tip_link_ = d.link_index(tip_link);
  // The path from the tip back to the root, then reversed: DOFs root first.
  std::vector<int> path;
  for (int link = tip_link_; d.links()[link].parent_joint >= 0;
       link = d.joints()[d.links()[link].parent_joint].parent_link) {
    path.push_back(d.links()[link].parent_joint);
  }
  std::reverse(path.begin(), path.end());
  joint_dof_.assign(d.joints().size(), -1);
  for (int j : path) {
    const Joint& joint = d.joints()[j];
    if (!joint.movable()) continue;
    if (joint.mimic) {
      throw ConfigError("Kinematics: joint '" + joint.name + "' on the chain to '" +
                        std::string(tip_link) + "' is a mimic joint; chain joints must be free");
    }
    joint_dof_[j] = static_cast<int>(dof_joints_.size());
    dof_joints_.push_back(j);
  }
  if (dof() > kMaxDof) {
    std::ostringstream out;
    out << "Kinematics: the chain to '" << tip_link << "' has " << dof()
        << " movable joints, at most " << kMaxDof << " are supported";
    throw ConfigError(out.str());
  }
  link_dof_mask_.assign(d.links().size(), 0u);
  axis_is_z_.assign(d.joints().size(), false);
  for (std::size_t j = 0; j < d.joints().size(); ++j) {
    const Joint& joint = d.joints()[j];
    axis_is_z_[j] = joint.axis == Eigen::Vector3d::UnitZ();
    std::uint32_t mask = link_dof_mask_[joint.parent_link];
    if (joint_dof_[j] >= 0) mask |= 1u << joint_dof_[j];
    link_dof_mask_[joint.child_link] = mask;  // parents come first (RobotDescription's order)
  }
  lower_.resize(dof());
  upper_.resize(dof());
  max_velocity_.resize(dof());
  for (int i = 0; i < dof(); ++i) {
    const Joint& joint = d.joints()[dof_joints_[i]];
    lower_[i] = joint.lower;
    upper_[i] = joint.upper;
    max_velocity_[i] = joint.max_velocity;
  }
}

KinematicState Kinematics::make_state() const {
  const RobotDescription& d = *description_;
  KinematicState s;
  s.base_T_link.assign(d.links().size(), Eigen::Isometry3d::Identity());
  s.joint_positions.assign(d.joints().size(), 0.0);
  for (std::size_t j = 0; j < d.joints().size(); ++j) {
    const Joint& joint = d.joints()[j];
    if (joint.movable()) s.joint_positions[j] = std::clamp(0.0, joint.lower, joint.upper);
  }
  return s;
}

void Kinematics::check_positions(const JointVectorRef& q, std::string_view what) const {
  if (q.size() != dof()) {
    std::ostringstream out;
    out << what << " has " << q.size() << " entries, expected " << dof() << " (the DOF of the "
        << "chain to '" << description_->links()[tip_link_].name << "')";
    throw ConfigError(out.str());
  }
  for (int i = 0; i < dof(); ++i) {
    if (!std::isfinite(q[i])) {
      std::ostringstream out;
      out << what << "[" << i << "] = " << q[i] << " (joint '"
          << description_->joints()[dof_joints_[i]].name << "'): expected a finite number";
      throw ConfigError(out.str());
    }
  }
}

void Kinematics::forward(const JointVectorRef& q, KinematicState& state) const {
  check_positions(q, "Kinematics::forward: q");
  const RobotDescription& d = *description_;
  if (state.base_T_link.size() != d.links().size() ||
      state.joint_positions.size() != d.joints().size()) {
    state = make_state();
  }
  for (int i = 0; i < dof(); ++i) state.joint_positions[dof_joints_[i]] = q[i];
  const auto& joints = d.joints();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].mimic) {
      const Joint::Mimic& m = *joints[j].mimic;
      state.joint_positions[j] = m.multiplier * state.joint_positions[m.joint] + m.offset;
    }
  }
  state.base_T_link[0].setIdentity();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const Joint& joint = joints[j];
    Eigen::Isometry3d& t = state.base_T_link[joint.child_link];
    t = state.base_T_link[joint.parent_link] * joint.origin;
    apply_motion(joint, axis_is_z_[j], state.joint_positions[j], t);
  }
}

void Kinematics::set_off_chain_position(KinematicState& state, int joint, double position) const {
  const RobotDescription& d = *description_;
  if (joint < 0 || joint >= static_cast<int>(d.joints().size())) {
    throw ConfigError("Kinematics::set_off_chain_position: joint index " + std::to_string(joint) +
                      " out of range");
  }
  const Joint& j = d.joints()[joint];
  if (!j.movable() || j.mimic || joint_dof_[joint] >= 0) {
    throw ConfigError("Kinematics::set_off_chain_position: joint '" + j.name +
                      "' is fixed, a mimic or a chain DOF; expected an independent off-chain "
                      "joint");
  }
  if (!std::isfinite(position)) {
    throw ConfigError("Kinematics::set_off_chain_position: position of joint '" + j.name +
                      "' is not finite");
  }
  if (state.joint_positions.size() != d.joints().size()) state = make_state();
  state.joint_positions[joint] = position;
}

JointVector Kinematics::positions(const KinematicState& state) const {
  JointVector q(dof());
  for (int i = 0; i < dof(); ++i) q[i] = state.joint_positions.at(dof_joints_[i]);
  return q;
}

const Eigen::Isometry3d& Kinematics::base_T_link(const KinematicState& state, int link) const {
  if (link < 0 || link >= static_cast<int>(state.base_T_link.size())) {
    throw ConfigError("Kinematics::base_T_link: link index " + std::to_string(link) +
                      " out of range");
  }
  return state.base_T_link[link];
}

void Kinematics::jacobian(const KinematicState& state, int link,
                          const Eigen::Vector3d& link_p_point, Jacobian& out) const {
  const Eigen::Vector3d p = base_T_link(state, link) * link_p_point;
  const std::uint32_t mask = link_dof_mask_[link];
  out.setZero(6, dof());
  const RobotDescription& d = *description_;
  for (int i = 0; i < dof(); ++i) {
    if (!(mask & (1u << i))) continue;
    const Joint& joint = d.joints()[dof_joints_[i]];
    // The joint frame is the child link's frame: its origin is on the axis, and the rotation
    // about the axis leaves the axis fixed.
    const Eigen::Isometry3d& t = state.base_T_link[joint.child_link];
    const Eigen::Vector3d z = t.linear() * joint.axis;
    if (joint.type == JointType::Prismatic) {
      out.col(i).head<3>() = z;
    } else {
      out.col(i).head<3>() = z.cross(p - t.translation());
      out.col(i).tail<3>() = z;
    }
  }
}

Jacobian Kinematics::jacobian(const KinematicState& state, int link,
                              const Eigen::Vector3d& link_p_point) const {
  Jacobian j;
  jacobian(state, link, link_p_point, j);
  return j;
}

JointVector Kinematics::clamp_to_limits(const JointVectorRef& q) const {
  check_positions(q, "Kinematics::clamp_to_limits: q");
  JointVector r(dof());
  for (int i = 0; i < dof(); ++i) r[i] = std::clamp(q[i], lower_[i], upper_[i]);
  return r;
}

bool Kinematics::within_limits(const JointVectorRef& q, double tolerance) const {
  check_positions(q, "Kinematics::within_limits: q");
  for (int i = 0; i < dof(); ++i)
    if (q[i] < lower_[i] - tolerance || q[i] > upper_[i] + tolerance) return false;
  return true;
}

}  // namespace seegrasp::sim
