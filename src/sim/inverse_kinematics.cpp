#include "seegrasp/sim/inverse_kinematics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"

namespace seegrasp::sim {

void IkConfig::validate() const {
  constexpr const char* where = "IkConfig";
  if (max_iterations < 1) check::fail(where, "max_iterations", max_iterations, "an integer >= 1");
  check::positive(where, "position_tolerance", position_tolerance);
  check::positive(where, "orientation_tolerance", orientation_tolerance);
  check::positive(where, "damping", damping);
  check::positive(where, "max_step", max_step);
  check::non_negative(where, "limit_margin", limit_margin);
  check::non_negative(where, "centering_gain", centering_gain);
  if (restarts < 0) check::fail(where, "restarts", restarts, "an integer >= 0");
  check::positive(where, "restart_spread", restart_spread);
}

namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// Pose error [p_target - p; rotation vector of R_target R^T], base frame.
Vector6 pose_error(const Eigen::Isometry3d& current, const Eigen::Isometry3d& target,
                   bool orientation) {
  Vector6 e;
  e.head<3>() = target.translation() - current.translation();
  if (orientation) {
    const Eigen::AngleAxisd aa(target.linear() * current.linear().transpose());
    e.tail<3>() = aa.angle() * aa.axis();
  } else {
    e.tail<3>().setZero();
  }
  return e;
}

// Orientation error counts like 0.1 m per rad in the merit function: both must vanish anyway,
// this only balances the line search.
double merit(const Vector6& e) {
  constexpr double kRotationScale = 0.1;
  return e.head<3>().squaredNorm() + kRotationScale * kRotationScale * e.tail<3>().squaredNorm();
}

struct Attempt {
  JointVector q;
  Vector6 e;
  int iterations = 0;
};

// One damped-least-squares descent from q (already within [lo, hi]).
Attempt descend(const Kinematics& kin, int link, const Eigen::Isometry3d& target, JointVector q,
                const JointVector& lo, const JointVector& hi, const IkConfig& config,
                KinematicState& ws) {
  const int n = kin.dof();
  auto clamp = [&](JointVector& v) {
    for (int i = 0; i < n; ++i) v[i] = std::clamp(v[i], lo[i], hi[i]);
  };
  kin.forward(q, ws);
  Vector6 e = pose_error(kin.base_T_link(ws, link), target, config.orientation);
  double f = merit(e);
  double lambda = config.damping;
  Jacobian j;
  JointVector trial(n), centre(n);
  int it = 0;
  for (; it < config.max_iterations; ++it) {
    if (e.head<3>().norm() <= config.position_tolerance &&
        e.tail<3>().norm() <= config.orientation_tolerance) {
      break;
    }
    kin.jacobian(ws, link, Eigen::Vector3d::Zero(), j);
    if (!config.orientation) j.bottomRows<3>().setZero();
    // Joints at a limit whose gradient pushes outward are frozen for this step.
    const JointVector gradient = j.transpose() * e;
    for (int i = 0; i < n; ++i) {
      if ((q[i] <= lo[i] && gradient[i] < 0) || (q[i] >= hi[i] && gradient[i] > 0)) {
        j.col(i).setZero();
      }
    }
    // Joint centring, faded out as the error shrinks so it cannot stall convergence.
    const double fade = std::min(1.0, std::sqrt(f) / 0.05);
    for (int i = 0; i < n; ++i) {
      const double half = 0.5 * (hi[i] - lo[i]);
      centre[i] = (std::isfinite(half) && half > 0)
                      ? -config.centering_gain * fade * (q[i] - 0.5 * (hi[i] + lo[i])) / half
                      : 0.0;
    }
    bool improved = false;
    for (int attempt = 0; attempt < 12 && !improved; ++attempt) {
      Matrix6 a = j * j.transpose();
      a.diagonal().array() += lambda * lambda;
      const Eigen::LDLT<Matrix6> ldlt(a);
      // Task step plus the centring step projected into the task's (damped) null space.
      JointVector dq = j.transpose() * ldlt.solve(e);
      dq += centre - j.transpose() * ldlt.solve(j * centre);
      double largest = 0.0;  // a plain loop: GCC 12 misreads Eigen's AVX-512 reduction here
      for (int i = 0; i < n; ++i) largest = std::max(largest, std::abs(dq[i]));
      if (largest > config.max_step) dq *= config.max_step / largest;
      trial = q + dq;
      clamp(trial);
      kin.forward(trial, ws);
      const Vector6 e_trial = pose_error(kin.base_T_link(ws, link), target, config.orientation);
      const double f_trial = merit(e_trial);
      if (f_trial < f) {
        q = trial;
        e = e_trial;
        f = f_trial;
        improved = true;
        lambda = std::max(lambda * 0.3, 1e-6);
      } else {
        lambda *= 4.0;  // more damping = shorter, more gradient-like step
      }
    }
    if (!improved) break;  // stuck (limits or a local minimum)
  }
  return Attempt{q, e, it};
}

}  // namespace

IkResult solve_ik(const Kinematics& kin, int link, const Eigen::Isometry3d& target,
                  const JointVectorRef& seed, const IkConfig& config, KinematicState* workspace) {
  config.validate();
  kin.check_positions(seed, "solve_ik: seed");
  if (link < 0 || link >= static_cast<int>(kin.description().links().size())) {
    throw ConfigError("solve_ik: link index " + std::to_string(link) + " out of range");
  }
  if (!target.matrix().allFinite()) throw ConfigError("solve_ik: target pose is not finite");
  KinematicState local;
  KinematicState& ws = workspace ? *workspace : (local = kin.make_state(), local);

  const int n = kin.dof();
  JointVector lo = kin.lower(), hi = kin.upper();
  for (int i = 0; i < n; ++i) {
    // Keep the margin only where the range allows it.
    if (hi[i] - lo[i] > 2 * config.limit_margin) {
      lo[i] += config.limit_margin;
      hi[i] -= config.limit_margin;
    }
  }
  auto converged = [&](const Vector6& e) {
    return e.head<3>().norm() <= config.position_tolerance &&
           e.tail<3>().norm() <= config.orientation_tolerance;
  };

  IkResult result;
  Rng rng(config.restart_seed);
  Attempt best;
  double best_f = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= config.restarts; ++k) {
    JointVector start = seed;
    if (k > 0) {
      for (int i = 0; i < n; ++i) start[i] += rng.uniform(-1.0, 1.0) * config.restart_spread;
    }
    for (int i = 0; i < n; ++i) start[i] = std::clamp(start[i], lo[i], hi[i]);
    Attempt a = descend(kin, link, target, start, lo, hi, config, ws);
    result.iterations += a.iterations;
    result.attempts = k + 1;
    const double f = merit(a.e);
    if (f < best_f) best_f = f, best = a;
    if (converged(a.e)) break;
  }
  kin.forward(best.q, ws);
  result.q = best.q;
  result.position_error = best.e.head<3>().norm();
  result.orientation_error = best.e.tail<3>().norm();
  result.success = converged(best.e);
  return result;
}

}  // namespace seegrasp::sim
