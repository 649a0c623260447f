// The paper's metrics and the success rule on synthetic signals, where the answer is known.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "seegrasp/core/error.hpp"
#include "seegrasp/eval/metrics.hpp"
#include "seegrasp/eval/success_criteria.hpp"
#include "seegrasp/sim/camera.hpp"

namespace seegrasp::eval {
namespace {

TEST(GammaMetric, IsTheEuclideanNormOfTheVelocity) {
  EXPECT_DOUBLE_EQ(gamma_metric({0.003, 0.004, 0.0}), 0.005);
  EXPECT_DOUBLE_EQ(gamma_metric(Eigen::Vector3d::Zero()), 0.0);
}

TEST(NormalizedWidthError, IsSignedAndNormalisedByTheOpeningRange) {
  // w_s = 60 mm, w_max = 100 mm: a width 0.5 mm below the object's is -0.0125 (Table 1's sign).
  EXPECT_NEAR(normalized_width_error(0.0595, 0.06, 0.10), -0.0125, 1e-12);
  EXPECT_NEAR(normalized_width_error(0.10, 0.06, 0.10), 1.0, 1e-12);
  EXPECT_NEAR(normalized_width_error(0.06, 0.06, 0.10), 0.0, 1e-12);
  EXPECT_THROW(normalized_width_error(0.05, 0.06, 0.06), ConfigError);
  EXPECT_THROW(normalized_width_error(NAN, 0.06, 0.1), ConfigError);
}

// A synthetic approach like the expert's: speed sqrt(2 a d), width closing at a constant rate
// over the last second. The synergy must be 0 far away, positive and growing as d shrinks.
TEST(SynergyCurve, GrowsAsTheDistanceShrinksForASynergisticApproach) {
  const double a = 0.3, dt = 0.04;
  std::vector<double> t, w, d;
  std::vector<Eigen::Vector3d> v;
  double distance = 0.25, width = 0.1;
  for (int k = 0; distance > 1e-4 && k < 1000; ++k) {
    const double speed = std::sqrt(2 * a * distance);
    const double time_to_go = std::sqrt(2 * distance / a);
    if (time_to_go < 1.0) width = std::max(0.05, width - 0.05 * dt);  // 50 mm/s closing
    t.push_back(k * dt);
    v.push_back(Eigen::Vector3d(0, 0, speed));
    w.push_back(width);
    d.push_back(distance);
    distance -= speed * dt;
  }
  const SynergyNormalization n{.max_speed = 0.5, .max_width_speed = 0.1, .min_arm_speed = 0.02};
  const std::vector<SynergySample> curve = synergy_curve(t, v, w, d, n);
  ASSERT_GT(curve.size(), 10u);
  std::vector<double> s, dist;
  for (const SynergySample& x : curve) {
    s.push_back(x.synergy);
    dist.push_back(x.distance);
    if (x.distance > 0.2) {
      EXPECT_EQ(x.synergy, 0.0) << "no closing far away";
    }
    // v_g = 0.05 / 0.1 = 0.5 while closing; v_a = |v| / 0.5.
    if (x.gripper > 0) {
      EXPECT_NEAR(x.synergy, 0.5 / x.arm, 1e-9);
    }
  }
  EXPECT_LT(spearman(s, dist), -0.8);
}

TEST(SynergyCurve, IsZeroBeforeArrivalForTheSequentialScheduleAndSkipsRest) {
  std::vector<double> t, w, d;
  std::vector<Eigen::Vector3d> v;
  for (int k = 0; k < 50; ++k) {  // approach, gripper open
    t.push_back(k * 0.04);
    v.push_back(Eigen::Vector3d(0.1, 0, 0));
    w.push_back(0.1);
    d.push_back(0.2 - 0.004 * k);
  }
  for (int k = 50; k < 60; ++k) {  // at rest, closing
    t.push_back(k * 0.04);
    v.push_back(Eigen::Vector3d::Zero());
    w.push_back(0.1 - 0.004 * (k - 49));
    d.push_back(0.0);
  }
  const std::vector<SynergySample> curve = synergy_curve(t, v, w, d, {});
  EXPECT_EQ(curve.size(), 50u) << "samples at rest have no synergy";
  for (const SynergySample& x : curve) EXPECT_EQ(x.synergy, 0.0);
}

TEST(SynergyCurve, RejectsVectorsOfDifferentSizes) {
  EXPECT_THROW(synergy_curve({0.0, 1.0}, {Eigen::Vector3d::Zero()}, {0.1, 0.1}, {0.1, 0.1}, {}),
               ConfigError);
}

TEST(Spearman, MatchesKnownValuesAndHandlesTies) {
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {5, 6, 7, 8, 7}), 0.82078268, 1e-6);  // with a tie
  EXPECT_NEAR(spearman({1, 2, 3, 4}, {40, 30, 20, 10}), -1.0, 1e-12);
  EXPECT_NEAR(spearman({1, 2, 3, 4}, {1, 4, 9, 16}), 1.0, 1e-12);  // monotone, not linear
  EXPECT_TRUE(std::isnan(spearman({1, 2, 3}, {2, 2, 2})));          // no spread
  EXPECT_TRUE(std::isnan(spearman({1, 2}, {1, 2})));                // too few
  EXPECT_THROW(spearman({1, 2, 3}, {1, 2}), ConfigError);
}

TEST(Median, IgnoresNonFiniteValues) {
  EXPECT_DOUBLE_EQ(median({3, 1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(median({4, 1, 3, 2}), 2.5);
  EXPECT_DOUBLE_EQ(median({NAN, 5, 1}), 3.0);
  EXPECT_TRUE(std::isnan(median({NAN})));
  EXPECT_DOUBLE_EQ(mean({1, NAN, 3}), 2.0);
}

TEST(MotionPeaks, MeasuresAccelerationAndJerkOfARamp) {
  // 0 -> 0.1 m/s over 100 ms at 1 kHz: a = 1 m/s^2 after a first jerk of 1 / 1e-3 m/s^3.
  MotionPeaks p;
  for (int k = 1; k <= 100; ++k) p.add(Eigen::Vector3d(0.001 * k, 0, 0), 1e-3);
  EXPECT_NEAR(p.peak_acceleration(), 1.0, 1e-9);
  EXPECT_NEAR(p.peak_jerk(), 1000.0, 1e-6);
  EXPECT_NEAR(p.peak_speed(), 0.1, 1e-12);
  p.add(Eigen::Vector3d(1, 0, 0), 0.0);  // ignored: dt 0
  EXPECT_EQ(p.samples(), 100u);
}

TEST(PathLength, SumsSegmentLengths) {
  EXPECT_DOUBLE_EQ(path_length({{0, 0, 0}, {3, 4, 0}, {3, 4, 1}}), 6.0);
  EXPECT_DOUBLE_EQ(path_length({}), 0.0);
}

// ---- the success rule's geometry ----

TEST(SuccessCriteria, ToleranceIsAQuarterOfTheRadiusByDefault) {
  const SuccessCriteria c;
  EXPECT_DOUBLE_EQ(c.position_tolerance(0.04), 0.01);
  SuccessCriteria bad;
  bad.hold_ticks = 0;
  EXPECT_THROW(bad.validate(), ConfigError);
  bad = SuccessCriteria{};
  bad.position_tolerance_fraction = 0;
  EXPECT_THROW(bad.validate(), ConfigError);
}

// Camera looking straight down at a ball of radius R resting on the table at the origin, grasp
// point at the ball's centre, fingers at w = 2R.
double clearance_at(double tilt_deg, double azimuth_deg, double radius) {
  const SuccessCriteria c;  // tips 10 mm past the centre, 20 mm thick fingers
  sim::TableConfig table;
  table.tilt_deg = tilt_deg;
  table.tilt_azimuth_deg = azimuth_deg;
  const Eigen::Vector3d centre(0.5, 0.0, 0.2);
  table.pivot = centre - radius * table.normal();  // the ball rests on the tilted table there
  Eigen::Isometry3d camera = sim::camera_pose_looking_along(
      centre + Eigen::Vector3d(0, 0, 0.1), Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0, -1, 0));
  return fingertip_table_clearance(c, camera, centre, 2 * radius, table);
}

TEST(FingertipClearance, IsTheGapBelowTheTipsOnAFlatTable) {
  // Tips 10 mm below the centre of a 30 mm ball on a flat table: 20 mm above it.
  EXPECT_NEAR(clearance_at(0.0, 0.0, 0.03), 0.02, 1e-12);
}

TEST(FingertipClearance, ShrinksWithTiltAlongTheClosingDirectionOnly) {
  // The fingers close along the camera's y = base -y: a slope along y brings the outer finger
  // corner toward the table; a slope along x (across the fingers) only their breadth.
  const double along = clearance_at(30.0, 90.0, 0.03);
  const double across = clearance_at(30.0, 0.0, 0.03);
  // Perpendicular distances of the lowest corner: along the slope the outer face (R + 20 mm
  // from the centre) drops by sin(t) per metre; across it only the half-breadth (10 mm) does.
  const double t = 30.0 * std::numbers::pi / 180.0;
  EXPECT_NEAR(along, 0.03 - (0.03 + 0.02) * std::sin(t) - 0.01 * std::cos(t), 1e-9);
  EXPECT_NEAR(across, 0.03 - 0.01 * std::sin(t) - 0.01 * std::cos(t), 1e-9);
  EXPECT_LT(along, across);
  EXPECT_LT(clearance_at(60.0, 90.0, 0.03), 0.0) << "a steep slope puts a finger in the table";
}

}  // namespace
}  // namespace seegrasp::eval
