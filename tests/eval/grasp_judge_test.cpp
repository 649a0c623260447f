// Every outcome of an episode, reached by a scripted sequence of facts: what the judge decides
// from ticks and physics steps, without the simulator.
#include "seegrasp/eval/grasp_judge.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace seegrasp::eval {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kWidth = 0.064;  // m, the controller's w_s

JudgeSetup physical() {
  JudgeSetup s;
  s.physical = true;
  s.period = 0.04;
  s.object_width = kWidth;
  s.position_tolerance = 0.0075;
  return s;
}

JudgeSetup virtual_gripper() {
  JudgeSetup s = physical();
  s.physical = false;
  return s;
}

ApproachTick tick(double time, bool converged, double error, double width,
                  control::Status status = control::Status::Approaching) {
  return ApproachTick{.time = time,
                      .status = converged ? control::Status::Converged : status,
                      .converged = converged,
                      .position_error = error,
                      .width = width,
                      .camera_moved = kInf};
}

StepFacts step(double time, double displacement = 0, double left = 0, double right = 0,
               double rise = 0, double support = 0) {
  return StepFacts{.time = time,
                   .displacement = displacement,
                   .robot_support_force = support,
                   .left_pad_force = left,
                   .right_pad_force = right,
                   .rise = rise};
}

// Approach until the controller converges at t = 1 s: the grasp is triggered.
void approach(GraspJudge& j, double push = 0.0) {
  for (int k = 0; k < 25; ++k) {
    ASSERT_FALSE(j.on_tick(tick(0.04 * k, false, 0.05, 0.08)));
    ASSERT_FALSE(j.on_step(step(0.04 * k, push * k / 24.0)));
  }
  ASSERT_TRUE(j.on_tick(tick(1.0, true, 0.002, 0.07)));
  ASSERT_TRUE(j.grasp_triggered());
  ASSERT_FALSE(j.ended());
}

TEST(GraspJudge, AGraspHeldThroughTheLiftIsLifted) {
  GraspJudge j(physical());
  approach(j);
  EXPECT_DOUBLE_EQ(j.time_to_grasp(), 1.0);
  j.on_step(step(1.1, 0.0005, 20, 20));
  j.on_grasp_closed(step(1.1, 0.0005, 20, 20), true);
  EXPECT_TRUE(j.holding());
  j.on_step(step(2.0, 0, 20, 20, 0.05));
  j.on_step(step(2.5, 0, 20, 20, 0.081));  // lifted_height reached here
  j.on_step(step(3.0, 0, 20, 20, 0.1));
  j.on_hold_end(step(5.0, 0, 19.8, 20.1, 0.1));
  EXPECT_TRUE(j.ended());
  EXPECT_EQ(j.outcome(), Outcome::Lifted);
  EXPECT_TRUE(j.success());
  EXPECT_DOUBLE_EQ(j.time_to_lift(), 2.5);
  EXPECT_NEAR(j.grasp_force(), 19.8, 1e-12);
  EXPECT_FALSE(j.knocked());
  EXPECT_NEAR(j.max_displacement_before_grasp(), 0.0005, 1e-12);
}

TEST(GraspJudge, ThePeakContactForceCountsTheApproachOnly) {
  GraspJudge j(physical());
  EXPECT_EQ(j.peak_contact_force_before_grasp(), 0.0);
  ASSERT_FALSE(j.on_tick(tick(0.0, false, 0.05, 0.08)));
  ASSERT_FALSE(j.on_step(step(0.001, 0, 12.0, 3.0)));  // a pad brushes the object
  StepFacts palm = step(0.002);
  palm.hand_object_force = 75.0;  // the palm presses on a tall can's top
  ASSERT_FALSE(j.on_step(palm));
  // A finger grazes the table below the touch that ends the episode.
  ASSERT_FALSE(j.on_step(step(0.003, 0, 0, 0, 0, 0.4)));
  EXPECT_DOUBLE_EQ(j.peak_contact_force_before_grasp(), 75.0);
  ASSERT_TRUE(j.on_tick(tick(1.0, true, 0.002, 0.07)));
  ASSERT_TRUE(j.grasp_triggered());
  // The grasp's own squeeze is not a collision.
  j.on_step(step(1.1, 0, 140, 140));
  j.on_grasp_closed(step(1.1, 0, 140, 140), true);
  EXPECT_DOUBLE_EQ(j.peak_contact_force_before_grasp(), 75.0);
}

TEST(GraspJudge, TheCollisionReflexStopsAHardPushBeforeTheGraspOnly) {
  JudgeSetup s = physical();
  s.program.collision_reflex_force = 20.0;
  GraspJudge j(s);
  ASSERT_FALSE(j.on_tick(tick(0.0, false, 0.05, 0.08)));
  EXPECT_FALSE(j.on_step(step(0.001, 0, 19.0, 5.0)));  // under the threshold: goes on
  StepFacts palm = step(0.002);
  palm.hand_object_force = 21.0;
  EXPECT_TRUE(j.on_step(palm));  // the arm stops here
  EXPECT_TRUE(j.ended());
  EXPECT_EQ(j.outcome(), Outcome::CollisionReflex);
  EXPECT_FALSE(j.success());
  EXPECT_STREQ(to_string(Outcome::CollisionReflex), "collision reflex");

  GraspJudge grasping(s);
  approach(grasping);  // triggered
  EXPECT_FALSE(grasping.on_step(step(1.1, 0, 40, 40)));  // the grasp's own squeeze
  grasping.on_grasp_closed(step(1.1, 0, 40, 40), true);
  EXPECT_TRUE(grasping.holding());

  GraspJudge off(physical());  // no reflex: the push is only measured
  ASSERT_FALSE(off.on_tick(tick(0.0, false, 0.05, 0.08)));
  EXPECT_FALSE(off.on_step(palm));
  EXPECT_FALSE(off.ended());
  EXPECT_DOUBLE_EQ(off.peak_contact_force_before_grasp(), 21.0);
}

TEST(GraspJudge, APushBeyondTheKnockDistanceCountsEvenWhenLifted) {
  GraspJudge j(physical());
  approach(j, 0.015);
  j.on_grasp_closed(step(1.1, 0.015, 20, 20), true);
  j.on_hold_end(step(5.0, 0, 20, 20, 0.1));
  EXPECT_EQ(j.outcome(), Outcome::Lifted);
  EXPECT_TRUE(j.knocked());  // counted in knocked_rate
}

TEST(GraspJudge, AKnockedObjectThatIsNotHeldIsKnocked) {
  GraspJudge j(physical());
  approach(j, 0.03);
  j.on_grasp_closed(step(1.1, 0.03, 20, 0), true);  // one pad on it, the other on air
  EXPECT_TRUE(j.ended());
  EXPECT_EQ(j.outcome(), Outcome::Knocked);
  EXPECT_FALSE(j.success());
}

TEST(GraspJudge, FingersClosingOnAirAreAMiss) {
  GraspJudge j(physical());
  approach(j);
  j.on_grasp_closed(step(1.2, 0, 0, 0), true);
  EXPECT_EQ(j.outcome(), Outcome::Missed);
  // A grasp that never stopped within its time is a miss too.
  GraspJudge k(physical());
  approach(k);
  k.on_grasp_closed(step(2.0, 0, 20, 20), false);
  EXPECT_EQ(k.outcome(), Outcome::Missed);
}

TEST(GraspJudge, AnObjectDroppedDuringTheLiftSlipped) {
  GraspJudge j(physical());
  approach(j);
  j.on_grasp_closed(step(1.1, 0, 20, 20), true);
  j.on_step(step(2.0, 0, 20, 20, 0.04));
  j.on_hold_end(step(5.0, 0, 0, 0, 0.0));  // back on the table, the pads empty
  EXPECT_EQ(j.outcome(), Outcome::Slipped);
  EXPECT_TRUE(std::isnan(j.time_to_lift()));
  // Still in the hand but hanging lower than lifted_height: slipped as well.
  GraspJudge k(physical());
  approach(k);
  k.on_grasp_closed(step(1.1, 0, 20, 20), true);
  k.on_hold_end(step(5.0, 0, 20, 20, 0.05));
  EXPECT_EQ(k.outcome(), Outcome::Slipped);
}

TEST(GraspJudge, PressingOnASupportStopsTheEpisodeAsFingersInTable) {
  GraspJudge j(physical());
  ASSERT_FALSE(j.on_tick(tick(0.0, false, 0.05, 0.08)));
  EXPECT_FALSE(j.on_step(step(0.004, 0, 0, 0, 0, 0.3)));  // a graze under the threshold
  EXPECT_TRUE(j.on_step(step(0.008, 0, 0, 0, 0, 2.0)));
  EXPECT_EQ(j.outcome(), Outcome::TableCollision);
  EXPECT_STREQ(to_string(j.outcome()), "fingers in table");
  // After the grasp has closed the lift carries the fingers away: no longer judged.
  GraspJudge k(physical());
  approach(k);
  k.on_grasp_closed(step(1.1, 0, 20, 20), true);
  EXPECT_FALSE(k.on_step(step(1.2, 0, 20, 20, 0.0, 5.0)));
}

TEST(GraspJudge, NoDetectionForASecondLosesTheTarget) {
  GraspJudge j(physical());
  bool over = false;
  int k = 0;
  for (; k < 100 && !over; ++k) {
    over = j.on_tick(tick(0.04 * k, false, 0.05, 0.08, control::Status::NoTarget));
  }
  EXPECT_EQ(j.outcome(), Outcome::LostTarget);
  EXPECT_EQ(k, 25);  // 1 s at 25 Hz
  EXPECT_STREQ(to_string(j.outcome()), "lost target");
}

TEST(GraspJudge, NoTriggerInTimeIsATimeout) {
  GraspJudge j(physical());
  for (int k = 0; k < 10; ++k) ASSERT_FALSE(j.on_tick(tick(0.04 * k, false, 0.05, 0.08)));
  j.on_timeout();
  EXPECT_EQ(j.outcome(), Outcome::Timeout);
  EXPECT_FALSE(j.success());
}

TEST(GraspJudge, AnObjectPushedAwayBeforeAnyGraspIsKnockedNotATimeoutOrALoss) {
  // A can knocked over rolls away: the controller chases it until the time is up, or loses it.
  for (const bool lose : {false, true}) {
    GraspJudge j(physical());
    bool over = false;
    for (int k = 0; k < 100 && !over; ++k) {
      j.on_step(step(0.04 * k, 0.002 * k));
      over = j.on_tick(tick(0.04 * k, false, 0.05, 0.08,
                            lose ? control::Status::NoTarget : control::Status::Approaching));
    }
    if (!lose) j.on_timeout();
    EXPECT_EQ(j.outcome(), Outcome::Knocked) << lose;
    EXPECT_TRUE(j.knocked());
    EXPECT_FALSE(j.success());
  }
  // Pushed less than the knock distance: still a timeout.
  GraspJudge j(physical());
  j.on_step(step(0.5, 0.009));
  j.on_timeout();
  EXPECT_EQ(j.outcome(), Outcome::Timeout);
}

TEST(GraspJudge, AMovingObjectIsGraspedOnceTheControllerHasClosedTheHand) {
  JudgeSetup s = physical();
  s.judge_while_tracking = true;
  GraspJudge j(s);
  // Never converged; the width reaches w_s and stays there for hold_ticks ticks.
  for (int k = 0; k < s.rule.hold_ticks - 1; ++k) {
    ASSERT_FALSE(j.on_tick(tick(0.04 * k, false, 0.004, kWidth + 0.0005)));
  }
  EXPECT_TRUE(j.on_tick(tick(0.2, false, 0.004, kWidth)));
  EXPECT_TRUE(j.grasp_triggered());
  // A static scene waits for convergence.
  GraspJudge still(physical());
  for (int k = 0; k < 20; ++k) EXPECT_FALSE(still.on_tick(tick(0.04 * k, false, 0.004, kWidth)));
}

TEST(GraspJudge, VirtualGripperJudgesGeometryAtConvergence) {
  GraspJudge held(virtual_gripper());
  bool over = false;
  for (int k = 0; k < 10 && !over; ++k) over = held.on_tick(tick(1.0 + 0.04 * k, true, 0.002, kWidth));
  EXPECT_EQ(held.outcome(), Outcome::Grasped);
  EXPECT_TRUE(held.success());
  EXPECT_DOUBLE_EQ(held.time_to_grasp(), 1.0);

  GraspJudge off(virtual_gripper());
  over = false;
  for (int k = 0; k < 10 && !over; ++k) over = off.on_tick(tick(1.0 + 0.04 * k, true, 0.02, kWidth));
  EXPECT_EQ(off.outcome(), Outcome::ConvergedOffTarget);

  JudgeSetup s = virtual_gripper();
  s.judge_while_tracking = true;
  GraspJudge tracking(s);
  over = false;
  for (int k = 0; k < 10 && !over; ++k) over = tracking.on_tick(tick(0.04 * k, false, 0.002, kWidth));
  EXPECT_EQ(tracking.outcome(), Outcome::GraspedTracking);

  // The virtual fingertips below the table turn the grasp into "fingers in table".
  held.apply_table_clearance(-0.001);
  EXPECT_EQ(held.outcome(), Outcome::TableCollision);
  EXPECT_FALSE(held.success());
}

TEST(GraspJudge, PrecisionRunsToStandstillAndNeverGrasps) {
  JudgeSetup s = physical();
  s.precision = true;
  GraspJudge j(s);
  bool over = false;
  int k = 0;
  for (; k < 100 && !over; ++k) {
    ApproachTick t = tick(0.04 * k, false, 0.001, kWidth);
    t.camera_moved = k < 20 ? 0.01 : 0.0;  // moving, then still
    over = j.on_tick(t);
  }
  EXPECT_FALSE(j.grasp_triggered());
  EXPECT_EQ(j.outcome(), Outcome::Standstill);
  EXPECT_TRUE(j.standstill());
  EXPECT_TRUE(j.success());
  EXPECT_EQ(k, 20 + s.rule.standstill_ticks);
}

}  // namespace
}  // namespace seegrasp::eval
