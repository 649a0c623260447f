#include "seegrasp/control/motion_limiter.hpp"

#include <algorithm>
#include <cmath>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::control {

void MotionLimits::validate() const {
  constexpr const char* where = "MotionLimits";
  check::positive(where, "max_speed", max_speed);
  check::positive(where, "max_accel", max_accel);
  check::positive(where, "max_jerk", max_jerk);
}

bool saturate(Eigen::Vector3d& v, double max_norm) noexcept {
  const double n = v.norm();
  if (!(n > max_norm) || !std::isfinite(n)) return false;
  v *= max_norm / n;
  return true;
}

namespace {

// Shortens `v` to at most `max_norm`, for the clamps inside a step.
void clamp_norm(Eigen::Vector3d& v, double max_norm) {
  const double n = v.norm();
  if (n > max_norm) v *= max_norm / n;
}

// Targets are saturated a hair inside the speed ball, so that arriving on a saturated target does
// not put the braking point a rounding error outside it (which would stall the approach).
constexpr double kTargetMargin = 1.0 - 1e-12;
constexpr int kBisectionSteps = 24;

}  // namespace

MotionLimiter::MotionLimiter(const MotionLimits& limits) : limits_(limits) { limits_.validate(); }

bool MotionLimiter::at_rest() const noexcept { return velocity_.isZero(0.0) && acceleration_.isZero(0.0); }

void MotionLimiter::reset() noexcept {
  velocity_.setZero();
  acceleration_.setZero();
}

bool MotionLimiter::keeps_invariant(const Eigen::Vector3d& accel, double dt) const {
  const Eigen::Vector3d next = velocity_ + accel * dt;
  const double s2 = limits_.max_speed * limits_.max_speed;
  if (next.squaredNorm() > s2) return false;
  // Where braking at full jerk from `accel` would carry the velocity (the integral a^2 / 2J).
  const Eigen::Vector3d braked = next + accel * (accel.norm() / (2.0 * limits_.max_jerk));
  return braked.squaredNorm() <= s2;
}

LimitResult MotionLimiter::step(const Eigen::Vector3d& target_in, double dt) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt) || !target_in.allFinite()) return LimitResult::Refused;
  const double jerk = limits_.max_jerk;
  const double accel_max = limits_.max_accel;
  const double dj = jerk * dt;  // the largest change of acceleration this step

  Eigen::Vector3d target = target_in;
  saturate(target, limits_.max_speed * kTargetMargin);
  const Eigen::Vector3d error = target - velocity_;
  const Eigen::Vector3d previous = velocity_;

  // Arrive exactly when the step is gentle enough that the next one can drop the acceleration to
  // zero: this is how ramps end at exactly zero instead of creeping toward it.
  const Eigen::Vector3d exact = error / dt;
  const double exact_norm = exact.norm();
  if (exact_norm <= std::min(accel_max, dj) && (exact - acceleration_).norm() <= dj &&
      keeps_invariant(exact, dt)) {
    velocity_ = target;
  } else {
    // The largest m with m dt + m^2 / 2J <= |error|: accelerating at m this step and braking at
    // full jerk afterwards gains at most |error| (the braking's gain is a right Riemann sum of a
    // decreasing ramp, below its integral m^2 / 2J, whatever the later time steps).
    const double e = error.norm();
    Eigen::Vector3d desired = Eigen::Vector3d::Zero();
    if (e > 0.0) {
      const double m = std::min(accel_max, jerk * (std::sqrt(dt * dt + 2.0 * e / jerk) - dt));
      desired = error * (m / e);
    }
    Eigen::Vector3d change = desired - acceleration_;
    clamp_norm(change, dj);
    Eigen::Vector3d candidate = acceleration_ + change;
    // Projecting onto the acceleration ball cannot leave the jerk ball: the projection is
    // non-expansive and the current acceleration is inside both.
    clamp_norm(candidate, accel_max);
    if (!keeps_invariant(candidate, dt)) {
      // Braking at full jerk along the current acceleration always keeps the invariant.
      const double a = acceleration_.norm();
      const Eigen::Vector3d brake =
          a > dj ? Eigen::Vector3d(acceleration_ * (1.0 - dj / a)) : Eigen::Vector3d::Zero();
      // Every point between brake and candidate is inside the jerk and acceleration balls
      // (both are convex); search for the one nearest the candidate that keeps the invariant.
      double lo = 0.0, hi = 1.0;
      for (int i = 0; i < kBisectionSteps; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (keeps_invariant(brake + mid * (candidate - brake), dt)) {
          lo = mid;
        } else {
          hi = mid;
        }
      }
      candidate = brake + lo * (candidate - brake);
    }
    velocity_ = previous + candidate * dt;
  }
  // Stored as an observer measures it, so the next jerk bound is checked against the same number.
  acceleration_ = (velocity_ - previous) / dt;
  return velocity_ == target_in ? LimitResult::Reached : LimitResult::Limited;
}

}  // namespace seegrasp::control
