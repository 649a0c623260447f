// The expert's label for any state: the generator's field at rest, plus the object's velocity when
// asked, clipped and normalised as the dataset stores labels.
#include "seegrasp/expert/expert_label.hpp"

#include <gtest/gtest.h>

#include "seegrasp/core/error.hpp"

namespace seegrasp::expert {
namespace {

constexpr double kLimit = 0.5;

float normalised(double v) { return static_cast<float>((v + kLimit) / (2.0 * kLimit)); }

TEST(ExpertLabel, IsTheFieldForAnObjectAtRest) {
  const ExpertFieldConfig field;
  for (const Eigen::Vector3d& goal :
       {Eigen::Vector3d(0.03, -0.02, 0.25), Eigen::Vector3d(0.0, 0.0, 0.004),
        Eigen::Vector3d(0.01, 0.0, -0.02), Eigen::Vector3d(-0.08, 0.05, 0.0)}) {
    const ExpertCommand c = expert_command(field, goal, 0.035);
    for (bool feed_forward : {false, true}) {
      const ExpertLabel l = expert_label(
          field, kLimit, {.camera_p_goal = goal, .object_radius = 0.035}, feed_forward);
      EXPECT_EQ(l.velocity, c.velocity);
      EXPECT_EQ(l.width_fraction, c.width_fraction);
      for (int i = 0; i < 3; ++i) EXPECT_EQ(l.normalized[i], normalised(c.velocity[i]));
      EXPECT_EQ(l.normalized[3], static_cast<float>(c.width_fraction));
      EXPECT_EQ(l.clipped, 0);
    }
  }
}

TEST(ExpertLabel, PointsBackFromPastTheGoalAndSidewaysFromBesideIt) {
  const ExpertFieldConfig field;
  // Past the goal: the goal lies behind the camera (negative z), so the label backs away.
  const ExpertLabel past = expert_label(
      field, kLimit, {.camera_p_goal = {0.0, 0.0, -0.03}, .object_radius = 0.03}, true);
  EXPECT_LT(past.velocity.z(), 0.0);
  EXPECT_NEAR(past.velocity.x(), 0.0, 1e-15);
  // Beside it at the goal's depth: the straight field moves purely sideways toward it; with the
  // funnel it also backs off along the axis (the fingers would otherwise sweep into the object's
  // side).
  const ExpertLabel sideways = expert_label(
      field, kLimit, {.camera_p_goal = {-0.05, 0.0, 0.0}, .object_radius = 0.03}, true);
  EXPECT_LT(sideways.velocity.x(), 0.0);
  EXPECT_EQ(sideways.velocity.z(), 0.0);
  ExpertFieldConfig funnel = field;
  funnel.funnel_slope = 0.5;
  const ExpertLabel beside = expert_label(
      funnel, kLimit, {.camera_p_goal = {-0.05, 0.0, 0.0}, .object_radius = 0.03}, true);
  EXPECT_LT(beside.velocity.x(), 0.0);
  EXPECT_LT(beside.velocity.z(), 0.0);
}

TEST(ExpertLabel, AddsTheObjectsVelocityOnlyWhenAsked) {
  const ExpertFieldConfig field;
  const LabelState moving{.camera_p_goal = {0.004, 0.0, 0.01},
                          .object_radius = 0.03,
                          .camera_v_object = {0.05, -0.02, 0.0}};
  const ExpertLabel still = expert_label(field, kLimit, moving, false);
  const ExpertLabel follow = expert_label(field, kLimit, moving, true);
  EXPECT_EQ(still.velocity,
            expert_command(field, moving.camera_p_goal, moving.object_radius).velocity);
  EXPECT_TRUE(follow.velocity.isApprox(still.velocity + moving.camera_v_object, 1e-15));
  EXPECT_EQ(follow.width_fraction, still.width_fraction);
}

TEST(ExpertLabel, ClipsEachComponentToTheLabelRangeAndCountsIt) {
  const ExpertFieldConfig field;
  // Far away the field runs at max_speed 0.5 m/s; an object moving at 0.3 m/s along the same
  // axis pushes that component past the 0.5 m/s label range.
  const ExpertLabel l = expert_label(field, kLimit,
                                     {.camera_p_goal = {0.0, 0.0, 1.0},
                                      .object_radius = 0.025,
                                      .camera_v_object = {0.0, 0.0, 0.3}},
                                     true);
  EXPECT_EQ(l.clipped, 1);
  EXPECT_EQ(l.velocity.z(), kLimit);
  EXPECT_EQ(l.normalized[2], 1.0f);
}

TEST(ExpertLabel, RefusesStatesItCannotLabel) {
  const ExpertFieldConfig field;
  EXPECT_THROW(
      expert_label(field, kLimit, {.camera_p_goal = {0, 0, 0.1}, .object_radius = 0.0}, true),
      ConfigError);
  EXPECT_THROW(expert_label(field, kLimit,
                            {.camera_p_goal = {0, 0, 0.1},
                             .object_radius = 0.03,
                             .camera_v_object = {std::nan(""), 0, 0}},
                            true),
               ConfigError);
  EXPECT_THROW(
      expert_label(field, 0.0, {.camera_p_goal = {0, 0, 0.1}, .object_radius = 0.03}, true),
      ConfigError);
}

}  // namespace
}  // namespace seegrasp::expert
