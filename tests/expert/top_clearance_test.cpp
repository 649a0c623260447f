// A full-width top passed open and centred: the width held open until the fingertips are past
// the top, the motion aimed above the top while the hand is off its axis; nothing changes for a
// round object.
#include "seegrasp/expert/top_clearance.hpp"

#include <gtest/gtest.h>

#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/grasp_axis.hpp"

namespace seegrasp::expert {
namespace {

// A 100 mm can, 70 mm across: grasped 25 mm below its lid, the fingertips reach the lid 34 mm
// before the goal.
const sim::ObjectShape kCan = sim::ObjectShape::cylinder(0.035, 0.10);

TEST(TopClearance, TheHandStaysOpenUntilTheFingertipsArePastTheTop) {
  // Label scale 70..80 mm: the 5 mm margin each side needs the hand fully open.
  const TopClearance c = top_clearance(kCan, 0.070, 0.070, 0.080);
  EXPECT_NEAR(c.pass_height, sim::kGraspDepthBelowTop + kFingertipPastTcp, 1e-12);
  EXPECT_DOUBLE_EQ(c.open_fraction, 1.0);
  EXPECT_GT(c.pass.height, c.pass_height) << "the hand centres with its fingertips over the top";
  EXPECT_DOUBLE_EQ(c.pass.slack, 0.005);
  ExpertCommand closing{Eigen::Vector3d(0.0, 0.0, 0.05), 0.2};
  clear_top(closing, Eigen::Vector3d(0.0, 0.0, c.pass_height + 0.006), c);
  EXPECT_DOUBLE_EQ(closing.width_fraction, 1.0) << "fingertips 6 mm above the lid: open";
  ExpertCommand inside{Eigen::Vector3d(0.0, 0.0, 0.05), 0.2};
  clear_top(inside, Eigen::Vector3d(0.0, 0.0, c.pass_height - 0.006), c);
  EXPECT_DOUBLE_EQ(inside.width_fraction, 0.2) << "past the lid the schedule closes";
  EXPECT_EQ(inside.velocity, Eigen::Vector3d(0.0, 0.0, 0.05)) << "the width rule only";
  // A narrower can needs only part of the opening: (50 + 10 - 50) / (80 - 50).
  const TopClearance thin = top_clearance(sim::ObjectShape::cylinder(0.025, 0.10), 0.05, 0.05, 0.08);
  EXPECT_NEAR(thin.open_fraction, 1.0 / 3.0, 1e-12);
}

TEST(TopClearance, RoundObjectsAndLyingCansAreLeftAsTheyWere) {
  for (const sim::ObjectShape& s :
       {sim::ObjectShape::sphere(0.03), sim::ObjectShape::apple(0.03, 0.028, 0.025),
        sim::ObjectShape::lying_cylinder(0.03, 0.08)}) {
    const TopClearance c = top_clearance(s, 0.06, 0.06, 0.08);
    EXPECT_EQ(c.open_fraction, 0.0);
    EXPECT_EQ(c.pass.height, 0.0);
    ExpertCommand command{Eigen::Vector3d(0.01, 0.0, 0.05), 0.3};
    clear_top(command, Eigen::Vector3d(0.0, 0.0, 0.03), c);
    EXPECT_EQ(command.width_fraction, 0.3);
  }
  // No room on the label scale (w_s at the full opening): fully open, never an exception in the
  // loop; a negative margin is a configuration error.
  EXPECT_DOUBLE_EQ(top_clearance(kCan, 0.07, 0.08, 0.08).open_fraction, 1.0);
  EXPECT_THROW(top_clearance(kCan, 0.07, 0.07, 0.08, -0.001), ConfigError);
}

TEST(TopPass, OffTheAxisTheFieldCentresAboveTheTopThenComesDown) {
  const TopClearance c = top_clearance(kCan, 0.070, 0.070, 0.080);
  ExpertFieldConfig field;
  field.funnel_slope = 0.5;
  const double z = c.pass_height + 0.002;  // fingertips 2 mm over the lid
  // 8 mm off the axis: the open hand (5 mm each side) would land a finger on the lid.
  const ExpertCommand off = expert_command(field, Eigen::Vector3d(0.008, 0.0, z), 0.035, c.pass);
  EXPECT_LE(off.velocity.z(), 0.0) << "does not come down past the lid off its axis";
  EXPECT_GT(off.velocity.x(), 0.0) << "centres";
  // Without the top the funnel would come down here.
  EXPECT_GT(expert_command(field, Eigen::Vector3d(0.008, 0.0, z), 0.035).velocity.z(), 0.0);
  // Centred: down, as the plain field.
  const Eigen::Vector3d centred(0.001, 0.0, z);
  EXPECT_EQ(expert_command(field, centred, 0.035, c.pass).velocity,
            expert_command(field, centred, 0.035).velocity);
  // The width still closes by the distance to the goal itself.
  EXPECT_EQ(off.width_fraction,
            expert_command(field, Eigen::Vector3d(0.008, 0.0, z), 0.035).width_fraction);
  EXPECT_THROW(expert_command(field, centred, 0.035, TopPass{.height = 0.04, .slack = 0.0}),
               ConfigError);
}

}  // namespace
}  // namespace seegrasp::expert
