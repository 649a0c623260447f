#include "seegrasp/control/motion_limiter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "limit_checker.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"

namespace seegrasp::control {
namespace {

using testing::LimitChecker;

Eigen::Vector3d random_vector(Rng& rng, double scale) {
  return Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) * scale;
}

TEST(MotionLimiter, SaturateKeepsTheDirection) {
  Eigen::Vector3d v(3.0, 4.0, 0.0);
  EXPECT_TRUE(saturate(v, 1.0));
  EXPECT_NEAR(v.norm(), 1.0, 1e-15);
  EXPECT_NEAR(v.x() / v.y(), 0.75, 1e-15);
  Eigen::Vector3d w(0.1, 0.0, 0.0);
  EXPECT_FALSE(saturate(w, 1.0));
  EXPECT_EQ(w.x(), 0.1);
}

TEST(MotionLimiter, RejectsNanNegativeAndZeroLimits) {
  const double bad[] = {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()};
  for (double b : bad) {
    EXPECT_THROW(MotionLimiter(MotionLimits{b, 1, 1}), ConfigError);
    EXPECT_THROW(MotionLimiter(MotionLimits{1, b, 1}), ConfigError);
    EXPECT_THROW(MotionLimiter(MotionLimits{1, 1, b}), ConfigError);
  }
}

TEST(MotionLimiter, RefusesBadTimeStepsAndTargetsWithoutChangingState) {
  MotionLimiter limiter;
  limiter.step(Eigen::Vector3d(0.1, 0, 0), 0.01);
  const Eigen::Vector3d v = limiter.velocity();
  for (double dt : {0.0, -0.01, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_EQ(limiter.step(Eigen::Vector3d(0.1, 0, 0), dt), LimitResult::Refused);
  }
  EXPECT_EQ(limiter.step(Eigen::Vector3d(std::nan(""), 0, 0), 0.01), LimitResult::Refused);
  EXPECT_EQ(limiter.velocity(), v);
}

TEST(MotionLimiter, ReachesAConstantTargetExactlyWithoutOvershoot) {
  MotionLimiter limiter(MotionLimits{0.25, 2.0, 50.0});
  const Eigen::Vector3d target(0.1, -0.05, 0.02);
  double peak_along = 0.0;
  int steps = 0;
  while (limiter.velocity() != target && steps < 10000) {
    limiter.step(target, 1e-3);
    peak_along = std::max(peak_along, limiter.velocity().dot(target.normalized()));
    ++steps;
  }
  EXPECT_EQ(limiter.velocity(), target);
  EXPECT_LE(peak_along, target.norm() * (1 + 1e-12));
  // Jerk-limited S-curve for |dv| = 0.112 m/s with J = 50: 2 sqrt(dv / J) = 95 ms.
  EXPECT_GT(steps, 90);
  EXPECT_LT(steps, 130);
  limiter.step(target, 1e-3);
  EXPECT_EQ(limiter.step(target, 1e-3), LimitResult::Reached);
  EXPECT_TRUE(limiter.acceleration().isZero(0.0));
}

TEST(MotionLimiter, RampsToExactlyZeroAndRests) {
  MotionLimiter limiter(MotionLimits{0.25, 2.0, 50.0});
  for (int i = 0; i < 300; ++i) limiter.step(Eigen::Vector3d(0.25, 0, 0), 1e-3);
  int steps = 0;
  while (!limiter.at_rest() && steps < 10000) {
    limiter.step(Eigen::Vector3d::Zero(), 1e-3);
    ++steps;
  }
  EXPECT_TRUE(limiter.at_rest());
  EXPECT_LT(steps, 400);
}

TEST(MotionLimiter, SaturatesTheTargetToMaxSpeed) {
  MotionLimiter limiter(MotionLimits{0.25, 2.0, 50.0});
  for (int i = 0; i < 2000; ++i) limiter.step(Eigen::Vector3d(3.0, 4.0, 0.0), 1e-3);
  EXPECT_NEAR(limiter.velocity().norm(), 0.25, 1e-9);
  EXPECT_NEAR(limiter.velocity().x() / limiter.velocity().y(), 0.75, 1e-9);
}

// Long random sequences with arbitrary targets (reversals at full speed, huge targets), random
// limits and time steps spanning two orders of magnitude.
TEST(MotionLimiter, NeverExceedsItsLimitsOnRandomSequences) {
  std::uint64_t total = 0, violations = 0;
  double speed_ratio = 0, accel_ratio = 0, jerk_ratio = 0;
  for (int sequence = 0; sequence < 200; ++sequence) {
    Rng rng = Rng::for_item(7, sequence);
    const MotionLimits limits{std::exp(rng.uniform(std::log(0.05), std::log(2.0))),
                              std::exp(rng.uniform(std::log(0.2), std::log(20.0))),
                              std::exp(rng.uniform(std::log(5.0), std::log(5000.0)))};
    MotionLimiter limiter(limits);
    LimitChecker check(limits.max_speed, limits.max_accel, limits.max_jerk);
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    const double base_dt = rng.uniform() < 0.5 ? 1e-3 : 0.04;
    for (int k = 0; k < 2000; ++k) {
      const double u = rng.uniform();
      if (u < 0.05) {
        target = random_vector(rng, 3.0 * limits.max_speed);  // far outside: saturated
      } else if (u < 0.15) {
        target = -limiter.velocity().normalized() * limits.max_speed;  // reversal
      } else if (u < 0.25) {
        target = random_vector(rng, limits.max_speed);
      } else if (u < 0.3) {
        target.setZero();
      }
      const double dt = base_dt * rng.uniform(0.1, 3.0);
      limiter.step(target, dt);
      const std::string problem = check.add(limiter.velocity(), dt);
      ASSERT_TRUE(problem.empty()) << "sequence " << sequence << " step " << k << ": " << problem;
    }
    total += check.samples;
    violations += check.violations;
    speed_ratio = std::max(speed_ratio, check.max_speed_ratio);
    accel_ratio = std::max(accel_ratio, check.max_accel_ratio);
    jerk_ratio = std::max(jerk_ratio, check.max_jerk_ratio);
  }
  EXPECT_EQ(violations, 0u);
  std::printf(
      "[ limiter ] %llu steps, 0 violations; peak speed %.12f, accel %.12f, jerk %.12f "
      "of their limits\n",
      static_cast<unsigned long long>(total), speed_ratio, accel_ratio, jerk_ratio);
  // The limits are used, not just respected: the stress reaches them.
  EXPECT_GT(speed_ratio, 0.99);
  EXPECT_GT(accel_ratio, 0.99);
  EXPECT_GT(jerk_ratio, 0.99);
}

}  // namespace
}  // namespace seegrasp::control
