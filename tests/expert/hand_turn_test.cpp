// The turning expert's rule: its yaw rate, and the open hand and the hold that come in smoothly
// with the angle and the approach, so that labels never jump where the image barely changes.
#include "seegrasp/expert/hand_turn.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "seegrasp/core/error.hpp"

namespace seegrasp::expert {
namespace {

ExpertCommand approaching() {
  return ExpertCommand{Eigen::Vector3d(0.01, -0.02, 0.15), 0.3};
}

TEST(HandTurn, YawRateIsProportionalNearZeroAndSaturatesAtMaxRate) {
  const HandTurnConfig c;
  EXPECT_EQ(expert_yaw_rate(0.0, c), 0.0);
  EXPECT_NEAR(expert_yaw_rate(1e-4, c) / 1e-4, c.max_rate / c.knee, 1e-3);
  EXPECT_NEAR(expert_yaw_rate(1.5, c), c.max_rate, 0.01);
  EXPECT_NEAR(expert_yaw_rate(-1.5, c), -c.max_rate, 0.01);
}

TEST(HandTurn, LinedUpOrFarFromTheGoalTheFieldIsLeftAlone) {
  ExpertCommand lined_up = approaching();
  apply_hand_turn(lined_up, 0.05, Eigen::Vector3d(0, 0, 0.01));
  EXPECT_EQ(lined_up.velocity, approaching().velocity);
  EXPECT_EQ(lined_up.width_fraction, approaching().width_fraction);
  // Off the axis but before the hold: it keeps coming, open.
  ExpertCommand far = approaching();
  apply_hand_turn(far, 0.8, Eigen::Vector3d(0, 0, 0.10));
  EXPECT_EQ(far.velocity, approaching().velocity);
  EXPECT_EQ(far.width_fraction, 1.0);
}

TEST(HandTurn, OffTheAxisInsideTheHoldItWaitsOpenAndLateralMotionGoesOn) {
  ExpertCommand c = approaching();
  const double rate = apply_hand_turn(c, 0.8, Eigen::Vector3d(0.005, 0, 0.015));
  EXPECT_EQ(c.velocity.z(), 0.0);
  EXPECT_EQ(c.velocity.x(), 0.01);
  EXPECT_EQ(c.width_fraction, 1.0);
  EXPECT_GT(rate, 0.0);
  // A backward vz (past the goal) is never held.
  ExpertCommand back{Eigen::Vector3d(0, 0, -0.05), 0.0};
  apply_hand_turn(back, 0.8, Eigen::Vector3d(0, 0, -0.01));
  EXPECT_EQ(back.velocity.z(), -0.05);
}

TEST(HandTurn, TheCommandIsContinuousInTheAngleAndTheApproach) {
  // Steps of 1 mrad and 0.01 mm move no component by more than a small multiple of the step.
  double worst_angle = 0.0, worst_z = 0.0;
  for (double psi = 0.0; psi < 0.4; psi += 0.001) {
    ExpertCommand a = approaching(), b = approaching();
    apply_hand_turn(a, psi, Eigen::Vector3d(0, 0, 0.025));
    apply_hand_turn(b, psi + 0.001, Eigen::Vector3d(0, 0, 0.025));
    worst_angle = std::max({worst_angle, std::abs(a.velocity.z() - b.velocity.z()),
                            std::abs(a.width_fraction - b.width_fraction)});
  }
  for (double z = 0.0; z < 0.06; z += 1e-5) {
    ExpertCommand a = approaching(), b = approaching();
    apply_hand_turn(a, 0.5, Eigen::Vector3d(0, 0, z));
    apply_hand_turn(b, 0.5, Eigen::Vector3d(0, 0, z + 1e-5));
    worst_z = std::max(worst_z, std::abs(a.velocity.z() - b.velocity.z()));
  }
  EXPECT_LT(worst_angle, 0.02) << "per mrad";
  EXPECT_LT(worst_z, 2e-4) << "m/s per 0.01 mm";
}

TEST(HandTurn, ValidateNamesTheField) {
  EXPECT_THROW((HandTurnConfig{.max_rate = 0.0}.validate()), ConfigError);
  EXPECT_THROW((HandTurnConfig{.hold_within = 0.01}.validate()), ConfigError);
  HandTurnConfig{}.validate();
}

}  // namespace
}  // namespace seegrasp::expert
