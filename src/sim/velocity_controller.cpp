#include "seegrasp/sim/velocity_controller.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

void VelocityControllerConfig::validate() const {
  constexpr const char* where = "VelocityControllerConfig";
  check::positive(where, "singular_value_threshold", singular_value_threshold);
  check::positive(where, "max_damping", max_damping);
  check::in_range(where, "velocity_limit_scale", velocity_limit_scale, 1e-6, 1.0);
  check::non_negative(where, "position_margin", position_margin);
  check::non_negative(where, "orientation_gain", orientation_gain);
  check::positive(where, "limit_deceleration", limit_deceleration);
}

void joint_velocity_bounds(const Kinematics& kin, const JointVectorRef& q,
                           const VelocityControllerConfig& c, double horizon, JointVector& lo,
                           JointVector& hi) {
  const int n = kin.dof();
  lo.resize(n);
  hi.resize(n);
  for (int i = 0; i < n; ++i) {
    const double vmax = kin.max_velocity()[i] * c.velocity_limit_scale;
    // Room to the margin on each side; the bound is the slowest of the velocity limit, the
    // stopping speed sqrt(2 a d) and d / horizon.
    const double up = kin.upper()[i] - c.position_margin - q[i];
    const double down = q[i] - (kin.lower()[i] + c.position_margin);
    hi[i] = up >= 0 ? std::min({vmax, std::sqrt(2.0 * c.limit_deceleration * up), up / horizon})
                    : std::max(-vmax, up / horizon);
    lo[i] = down >= 0
                ? -std::min({vmax, std::sqrt(2.0 * c.limit_deceleration * down), down / horizon})
                : std::min(vmax, -down / horizon);
    if (hi[i] < lo[i]) hi[i] = lo[i] = 0.5 * (hi[i] + lo[i]);  // range narrower than 2 margins
  }
}

CartesianVelocityController::CartesianVelocityController(const Kinematics& kinematics,
                                                         int tool_link,
                                                         const VelocityControllerConfig& config)
    : kinematics_(kinematics), tool_link_(tool_link), config_(config) {
  config_.validate();
  if (tool_link < 0 || tool_link >= static_cast<int>(kinematics.description().links().size())) {
    throw ConfigError("CartesianVelocityController: tool link index " + std::to_string(tool_link) +
                      " out of range");
  }
}

namespace {

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

// Damped least squares through the eigen-decomposition of J J^T (6 x 6, fixed size: no heap):
// qd = J^T U diag(1 / (s^2 + lambda^2)) U^T x, lambda ramping in below the threshold.
JointVector dls(const Jacobian& j, const Vector6& x, const VelocityControllerConfig& c,
                double* min_singular_value, bool* damped) {
  const Matrix6 jjt = j * j.transpose();
  const Eigen::SelfAdjointEigenSolver<Matrix6> eig(jjt);
  const Eigen::Matrix<double, 6, 1> s2 = eig.eigenvalues().cwiseMax(0.0);
  const double s_min = std::sqrt(s2.minCoeff());
  double lambda2 = 0.0;
  if (s_min < c.singular_value_threshold) {
    const double r = s_min / c.singular_value_threshold;
    lambda2 = c.max_damping * c.max_damping * (1.0 - r * r);
  }
  if (min_singular_value) *min_singular_value = s_min;
  if (damped) *damped = lambda2 > 0.0;
  Vector6 y = eig.eigenvectors().transpose() * x;
  for (int k = 0; k < 6; ++k) {
    const double d = s2[k] + lambda2;
    // A direction with neither motion nor damping (exactly singular, lambda = 0 is impossible
    // below the threshold) gets no velocity rather than a division by zero.
    y[k] = d > 1e-300 ? y[k] / d : 0.0;
  }
  return j.transpose() * (eig.eigenvectors() * y);
}

void check_solve_input(const Eigen::Vector3d& tool_velocity, double horizon) {
  if (!tool_velocity.allFinite()) {
    std::ostringstream out;
    out << "CartesianVelocityController::solve: tool_velocity = (" << tool_velocity.transpose()
        << ") m/s: expected finite values";
    throw ConfigError(out.str());
  }
  check::positive("CartesianVelocityController::solve", "horizon", horizon);
}

// The wanted tool twist: the commanded linear velocity, and an angular velocity that turns the
// tool back to the held orientation (none without one).
Vector6 task_twist(const Eigen::Vector3d& tool_velocity, const Eigen::Vector3d& tool_angular,
                   const Eigen::Matrix3d& tool_R_base, const Eigen::Matrix3d* base_R_hold,
                   double orientation_gain) {
  Vector6 x;
  x.head<3>() = tool_velocity;
  x.tail<3>() = tool_angular;
  if (base_R_hold && orientation_gain > 0) {
    // Body-frame rotation from the current to the held orientation.
    const Eigen::AngleAxisd err(tool_R_base * (*base_R_hold));
    x.tail<3>() += orientation_gain * err.angle() * err.axis();
  }
  return x;
}

// The unfrozen joint that leaves its position bounds by the most (relative to its velocity
// limit), or -1 if none does.
int worst_offender(const JointVector& qd, const JointVector& lo, const JointVector& hi,
                   const JointVector& vmax, std::uint32_t frozen) {
  int worst = -1;
  double worst_excess = 0.0;
  for (int i = 0; i < qd.size(); ++i) {
    if (frozen & (1u << i)) continue;
    // Excess relative to the velocity limit, so joints compare fairly.
    const double excess = std::max(qd[i] - hi[i], lo[i] - qd[i]) / vmax[i];
    // Velocity-limit excess alone is handled by the uniform scaling below; only position
    // bounds (tighter than the velocity limit) freeze a joint.
    const bool position_bound =
        (qd[i] > hi[i] && hi[i] < vmax[i]) || (qd[i] < lo[i] && lo[i] > -vmax[i]);
    if (position_bound && excess > worst_excess) worst = i, worst_excess = excess;
  }
  return worst;
}

// Saturation in the null space, simplified: freeze the worst offender at its bound, subtract
// its motion from the task and re-solve with the rest, until no joint leaves its interval.
JointVector saturate_in_null_space(const Jacobian& j, const Vector6& x, const JointVector& lo,
                                   const JointVector& hi, const JointVector& vmax,
                                   const VelocityControllerConfig& config, VelocityCommand& cmd) {
  const int n = static_cast<int>(lo.size());
  JointVector frozen_velocity = JointVector::Zero(n);
  std::uint32_t frozen = 0;
  Jacobian active = j;
  JointVector qd(n);
  for (int round = 0; round <= n; ++round) {
    const Vector6 task = x - j * frozen_velocity;
    double* s_min = round == 0 ? &cmd.min_singular_value : nullptr;
    bool* damped = round == 0 ? &cmd.damped : nullptr;
    qd = dls(active, task, config, s_min, damped) + frozen_velocity;
    const int worst = worst_offender(qd, lo, hi, vmax, frozen);
    if (worst < 0) break;
    frozen |= 1u << worst;
    frozen_velocity[worst] = std::clamp(qd[worst], lo[worst], hi[worst]);
    active.col(worst).setZero();
    ++cmd.frozen_joints;
  }
  return qd;
}

// One factor for the velocity limits keeps the Cartesian direction; returns it.
double scale_to_velocity_limits(const JointVector& vmax, JointVector& qd) {
  double scale = 1.0;
  for (int i = 0; i < qd.size(); ++i) {
    const double a = std::abs(qd[i]);
    if (a > vmax[i]) scale = std::min(scale, vmax[i] / a);
  }
  qd *= scale;
  return scale;
}

}  // namespace

VelocityCommand CartesianVelocityController::solve(const KinematicState& state,
                                                   const Eigen::Vector3d& tool_velocity,
                                                   const Eigen::Matrix3d* base_R_hold,
                                                   double horizon,
                                                   const Eigen::Vector3d& tool_angular_velocity) const {
  check_solve_input(tool_velocity, horizon);
  if (!tool_angular_velocity.allFinite()) {
    std::ostringstream out;
    out << "CartesianVelocityController::solve: tool_angular_velocity = ("
        << tool_angular_velocity.transpose() << ") rad/s: expected finite values";
    throw ConfigError(out.str());
  }
  const Kinematics& kin = kinematics_;
  const int n = kin.dof();
  VelocityCommand cmd;
  cmd.joint_velocities.setZero(n);

  const Eigen::Matrix3d tool_R_base = kin.base_T_link(state, tool_link_).linear().transpose();
  Jacobian j;
  kin.jacobian(state, tool_link_, Eigen::Vector3d::Zero(), j);
  // Tool-frame Jacobian: both the linear and the angular rows rotated into the tool frame.
  j.topRows<3>() = tool_R_base * j.topRows<3>();
  j.bottomRows<3>() = tool_R_base * j.bottomRows<3>();
  const Vector6 x = task_twist(tool_velocity, tool_angular_velocity, tool_R_base, base_R_hold,
                               config_.orientation_gain);

  const JointVector q = kin.positions(state);
  const JointVector vmax = kin.max_velocity() * config_.velocity_limit_scale;
  JointVector lo, hi;
  joint_velocity_bounds(kin, q, config_, horizon, lo, hi);

  JointVector qd = saturate_in_null_space(j, x, lo, hi, vmax, config_, cmd);
  const double scale = scale_to_velocity_limits(vmax, qd);
  // Safety net for the position bounds after scaling (scaling towards zero keeps a joint inside
  // an interval that contains zero; one past its margin may need the clamp).
  for (int i = 0; i < n; ++i) qd[i] = std::clamp(qd[i], std::min(lo[i], 0.0), std::max(hi[i], 0.0));
  cmd.scale = scale;
  if (!qd.allFinite()) {
    cmd.fault = true;
    cmd.joint_velocities.setZero(n);
    return cmd;
  }
  cmd.joint_velocities = qd;
  return cmd;
}

}  // namespace seegrasp::sim
