#include "seegrasp/expert/expert_field.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "seegrasp/core/error.hpp"

namespace seegrasp::expert {
namespace {

struct Sample {
  double t, d, speed, width;
};

// Integrates the field with a fine step (1 ms) from a start displacement, at radius R.
std::vector<Sample> integrate(const ExpertFieldConfig& config, Eigen::Vector3d camera_p_goal,
                              double radius, double duration) {
  const double dt = 1e-3;
  std::vector<Sample> samples;
  for (double t = 0; t < duration; t += dt) {
    const ExpertCommand c = expert_command(config, camera_p_goal, radius);
    samples.push_back({t, camera_p_goal.norm(), c.velocity.norm(), c.width_fraction});
    camera_p_goal -= c.velocity * dt;
  }
  return samples;
}

TEST(ExpertField, SpeedIsZeroAtTheGoalAndGrowsWithDistance) {
  const ExpertFieldConfig config;
  EXPECT_EQ(expert_speed(config, 0.0), 0.0);
  double previous = 0.0;
  const double cap_distance = config.max_speed * config.max_speed / (2 * config.deceleration);
  for (double d = 1e-4; d < cap_distance; d *= 1.3) {
    const double v = expert_speed(config, d);
    EXPECT_GT(v, previous);
    previous = v;
  }
  EXPECT_DOUBLE_EQ(expert_speed(config, 10.0), config.max_speed);
}

TEST(ExpertField, TheSpeedProfileIsContinuousWhereTheTailBegins) {
  const ExpertFieldConfig config;
  const double dc = config.tail_distance();
  EXPECT_NEAR(expert_speed(config, dc * (1 - 1e-9)), expert_speed(config, dc * (1 + 1e-9)), 1e-9);
  EXPECT_NEAR(expert_speed(config, dc), std::sqrt(2 * config.deceleration * dc), 1e-12);
}

TEST(ExpertField, WithoutTheFunnelVelocityPointsAtTheGraspPose) {
  const ExpertFieldConfig config;
  const Eigen::Vector3d camera_p_goal(0.05, -0.02, 0.2);
  const ExpertCommand c = expert_command(config, camera_p_goal, 0.03);
  EXPECT_NEAR(c.velocity.normalized().dot(camera_p_goal.normalized()), 1.0, 1e-12);
}

// The funnel aims c |lateral error| short of the goal along the optical axis, and raises the
// speed so that the distance to the goal falls at the straight field's rate.
TEST(ExpertField, TheFunnelAimsShortOfTheGoalAndKeepsTheDistancesRate) {
  ExpertFieldConfig config;
  EXPECT_EQ(config.funnel_slope, 0.0) << "opt-in";
  config.funnel_slope = 0.5;
  const Eigen::Vector3d camera_p_goal(0.03, -0.04, 0.1);
  const Eigen::Vector3d aim(0.03, -0.04, 0.1 - config.funnel_slope * 0.05);
  const ExpertCommand c = expert_command(config, camera_p_goal, 0.03);
  EXPECT_NEAR(c.velocity.normalized().dot(aim.normalized()), 1.0, 1e-12);
  ExpertFieldConfig straight = config;
  straight.funnel_slope = 0.0;
  const ExpertCommand s = expert_command(straight, camera_p_goal, 0.03);
  EXPECT_NEAR(c.velocity.dot(camera_p_goal.normalized()), s.velocity.norm(), 1e-12);
  EXPECT_EQ(c.width_fraction, s.width_fraction);
  // On the axis it is the straight field.
  const ExpertCommand on_axis = expert_command(config, {0, 0, 0.1}, 0.03);
  EXPECT_NEAR((on_axis.velocity - expert_command(straight, {0, 0, 0.1}, 0.03).velocity).norm(), 0.0,
              1e-15);
  // Below the cone (close along the axis, far to the side) it backs off along the axis while
  // still closing in on the goal.
  const Eigen::Vector3d low(0.04, 0.0, 0.005);
  const ExpertCommand back = expert_command(config, low, 0.03);
  EXPECT_LT(back.velocity.z(), 0.0);
  EXPECT_GT(back.velocity.dot(low), 0.0);
  straight.funnel_slope = 2.0;
  EXPECT_THROW(straight.validate(), ConfigError);
}

// From an oblique start the straight field keeps the ratio of lateral to axial error; the funnel
// shrinks the lateral error first, so the last part of the approach runs along the axis (the
// fingers come down around the object).
TEST(ExpertField, TheFunnelEndsTheApproachAlongTheAxis) {
  const auto lateral_over_axial_at = [](double funnel, double distance) {
    ExpertFieldConfig config;
    config.funnel_slope = funnel;
    Eigen::Vector3d p(0.12, 0.05, 0.2);
    while (p.norm() > distance) p -= expert_command(config, p, 0.03).velocity * 1e-3;
    return p.head<2>().norm() / p.z();
  };
  const double start = std::hypot(0.12, 0.05) / 0.2;
  EXPECT_NEAR(lateral_over_axial_at(0.0, 0.03), start, 1e-3);
  EXPECT_NEAR(lateral_over_axial_at(0.0, 0.005), start, 1e-3);
  const double funnel_far = lateral_over_axial_at(0.5, 0.03);
  const double funnel_near = lateral_over_axial_at(0.5, 0.005);
  EXPECT_LT(funnel_far, 0.6 * start);
  EXPECT_LT(funnel_near, 0.8 * funnel_far) << "and it keeps narrowing toward the goal";
}

TEST(ExpertField, PositionIsQuadraticInTimeAndArrivesAtRest) {
  // Eq. 2: in the deceleration phase d(t) = a (T - t)^2 / 2, so sqrt(d) falls linearly in time.
  // The funnel bends the path but keeps the distance's profile.
  for (const double funnel : {0.0, 0.5}) {
    ExpertFieldConfig config;
    config.max_speed = 10.0;  // no cap: the whole approach is the quadratic phase plus the tail
    config.funnel_slope = funnel;
    const double radius = config.reference_radius;
    const auto samples = integrate(config, Eigen::Vector3d(0.1, 0.05, 0.25), radius, 4.0);
    const double T = quadratic_time_to_go(config, samples.front().d);
    for (const auto& s : samples) {
      if (s.d < 3 * config.tail_distance()) break;
      const double expected = 0.5 * config.deceleration * (T - s.t) * (T - s.t);
      EXPECT_NEAR(s.d, expected, 2e-3 * samples.front().d) << "funnel " << funnel << " t=" << s.t;
    }
    EXPECT_LT(samples.back().d, 1e-6);
    EXPECT_LT(samples.back().speed, 1e-5);
  }
}

TEST(ExpertField, WidthClosesLinearlyInTimeToTheObjectWidth) {
  // Eq. 3: while the gripper closes, the width fraction falls at a constant rate: 1/close_time at
  // the reference radius, (reference_radius / R) / close_time for a ball of radius R.
  const ExpertFieldConfig config;
  const double radius = 0.03;
  const double rate_expected = config.reference_radius / radius / config.close_time;
  const auto samples = integrate(config, Eigen::Vector3d(0.0, 0.1, 0.3), radius, 6.0);
  int closing = 0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].width > 0.02 && samples[i].width < 0.98) {
      const double rate = (samples[i - 1].width - samples[i].width) / 1e-3;
      EXPECT_NEAR(rate, rate_expected, 0.02 * rate_expected) << "t=" << samples[i].t;
      ++closing;
    }
  }
  EXPECT_GT(closing, 500);
  EXPECT_EQ(samples.front().width, 1.0);
  EXPECT_EQ(samples.back().width, 0.0);
}

TEST(ExpertField, TheGripperIsClosedInsideTheTail) {
  const ExpertFieldConfig config;
  EXPECT_GE(config.closed_distance(), config.tail_distance());
  EXPECT_EQ(expert_width_fraction(config, config.tail_distance()), 0.0);
  EXPECT_EQ(expert_width_fraction(config, config.closed_distance()), 0.0);
  EXPECT_EQ(expert_width_fraction(config, 0.0), 0.0);
  EXPECT_GT(expert_width_fraction(config, 1.1 * config.closed_distance()), 0.0);
  EXPECT_EQ(expert_width_fraction(config, 1.0), 1.0);
}

TEST(ExpertField, ABallTwiceAsLargeAtTwiceTheDistanceGetsTheSameLabel) {
  const ExpertFieldConfig config;
  const Eigen::Vector3d camera_p_goal(0.03, -0.01, 0.12);
  for (double scale : {0.5, 1.5, 2.0}) {
    const ExpertCommand a = expert_command(config, camera_p_goal, 0.025);
    const ExpertCommand b = expert_command(config, camera_p_goal * scale, 0.025 * scale);
    EXPECT_NEAR((a.velocity - b.velocity).norm(), 0.0, 1e-12);
    EXPECT_NEAR(a.width_fraction, b.width_fraction, 1e-12);
  }
}

TEST(ExpertField, LabelsOneMillimetreApartDifferByLessThanTwoPercentOfTheRange) {
  // The label invariant's tolerance holds for the field itself at the smallest radius,
  // where its gain is highest, for a label range of +-0.5 m/s; with the straight field and with
  // the funnel at 0.5 (the largest slope that keeps it: 0.75 gives 2.03%).
  ExpertFieldConfig config;
  const double range = 2 * 0.5;
  for (const double funnel : {0.0, 0.5}) {
    config.funnel_slope = funnel;
    Eigen::Vector3d worst = Eigen::Vector3d::Zero();
    for (double x = -0.004; x <= 0.004; x += 0.0005) {
      const Eigen::Vector3d p(x, 0.0, 0.0);
      const Eigen::Vector3d q = p + Eigen::Vector3d(0.0, 0.0, 0.001);
      const auto a = expert_command(config, p, config.reference_radius);
      const auto b = expert_command(config, q, config.reference_radius);
      worst = worst.cwiseMax((a.velocity - b.velocity).cwiseAbs());
    }
    EXPECT_LT(worst.maxCoeff(), 0.02 * range) << "funnel " << funnel;
  }
  config.funnel_slope = 0.0;
  // The width label (range 1) along the approach axis, densely around where closing ends.
  double worst_width = 0.0;
  for (double d = 0.0; d < 0.3; d += 1e-4) {
    worst_width = std::max(worst_width, std::abs(expert_width_fraction(config, d) -
                                                 expert_width_fraction(config, d + 0.001)));
  }
  EXPECT_LT(worst_width, 0.02);
}

TEST(ExpertField, RejectsBadInput) {
  const ExpertFieldConfig config;
  EXPECT_THROW(expert_command(config, Eigen::Vector3d(NAN, 0, 0), 0.03), ConfigError);
  EXPECT_THROW(expert_command(config, Eigen::Vector3d(0, 0, 0.1), 0.0), ConfigError);
  EXPECT_THROW(expert_command(config, Eigen::Vector3d(0, 0, 0.1), -0.03), ConfigError);
  ExpertFieldConfig bad;
  bad.final_gain = 60.0;
  EXPECT_THROW(bad.validate(), ConfigError);
  bad = ExpertFieldConfig{};
  bad.deceleration = NAN;
  EXPECT_THROW(bad.validate(), ConfigError);
  EXPECT_NO_THROW(ExpertFieldConfig{}.validate());
}

TEST(PaperLiteralExpert, GivesDifferentLabelsAtTheSamePose) {
  // Documents why paper-literal violates "same image, same label": two fixed-duration
  // demonstrations that pass the same pose do so with different velocities.
  const Eigen::Vector3d far(0.0, 0.0, 0.30), near(0.0, 0.0, 0.15);
  const PaperLiteralExpert a(far, 3.0), b(near, 3.0);
  // a reaches 0.15 m to go when (1 - t/T)^2 = 0.5.
  const double ta = 3.0 * (1.0 - std::sqrt(0.5));
  const double va = a.command(ta).velocity.norm();
  const double vb = b.command(0.0).velocity.norm();
  EXPECT_GT(std::abs(va - vb), 0.01);
}

}  // namespace
}  // namespace seegrasp::expert
