#pragma once
// The outcome of one episode, decided from what happens in it: the state machine that used to
// live inside EpisodeRunner::run, on plain facts, so that every outcome can be reached by a
// scripted sequence in a test.
//
// Virtual gripper (success_criteria.hpp): judged per control tick at convergence (also while
// tracking a moving object); precision protocol: at standstill.
// Physical gripper (grasp_program.hpp): the approach per control tick until the grasp is
// triggered; every physics step of the approach and of the grasp program for contacts and the
// object's motion; the grasp's closing; the end of the hold.
//
// Threading: one judge per episode.
#include "seegrasp/control/command.hpp"
#include "seegrasp/eval/episode_result.hpp"
#include "seegrasp/eval/grasp_program.hpp"
#include "seegrasp/eval/success_criteria.hpp"

namespace seegrasp::eval {

// One control tick of the approach, as the episode saw it.
struct ApproachTick {
  double time = 0.0;                   // s
  control::Status status = control::Status::NoTarget;
  bool converged = false;              // the controller's Converged latch
  double position_error = 0.0;         // m, |object centre - grasp point|
  double width = 0.0;                  // m, the commanded gripper width
  // m, the camera's displacement over the previous tick (infinity at the first tick: no
  // standstill before the arm had a chance to move).
  double camera_moved = 0.0;
};

// One physics step (physical gripper).
struct StepFacts {
  double time = 0.0;                   // s
  double displacement = 0.0;           // m, |object centre - where it would be untouched|
  double robot_support_force = 0.0;    // N, hand or fingers on table / plate / pedestal
  double hand_object_force = 0.0;      // N, the hand's body (not the pads) on the object
  double left_pad_force = 0.0;         // N
  double right_pad_force = 0.0;        // N
  double neighbour_force = 0.0;        // N, hand or fingers on a neighbour (clutter)
  double rise = 0.0;                   // m, object centre above its resting height
};

struct JudgeSetup {
  bool physical = true;
  bool precision = false;        // the precision protocol: run to standstill, never grasp
  // A moving object: virtual, it may be held without convergence; physical, the grasp may start
  // once the controller has closed the hand, converged or not.
  bool judge_while_tracking = false;
  double period = 0.04;          // s, the control tick
  double object_width = 0.05;    // m, w_s
  double position_tolerance = 0.0075;  // m, virtual rule
  SuccessCriteria rule;
  GraspProgram program;
};

class GraspJudge {
 public:
  explicit GraspJudge(const JudgeSetup& setup);

  // ---- the approach, once per control tick ----
  // True when the approach is over: the episode ended (ended()), or, physical, the grasp was
  // triggered (grasp_triggered()).
  bool on_tick(const ApproachTick& tick);
  bool grasp_triggered() const { return triggered_; }

  // ---- physical: every physics step of the approach and of the grasp program ----
  // True if the episode must stop now (the hand pressed on a support: "fingers in table").
  bool on_step(const StepFacts& facts);
  // The grasp's fingers stopped (or the grasp timed out: stopped = false). Ends the episode
  // (missed / knocked) unless both pads hold the object.
  void on_grasp_closed(const StepFacts& facts, bool stopped);
  bool holding() const { return holding_; }
  // The end of the hold: lifted, slipped or knocked.
  void on_hold_end(const StepFacts& facts);

  // The time ran out before an outcome.
  void on_timeout();
  // Virtual gripper on a table: a grasp whose virtual fingertips were below the table by more
  // than the rule allows becomes "fingers in the table".
  void apply_table_clearance(double clearance);

  bool ended() const { return ended_; }
  Outcome outcome() const { return outcome_; }
  bool success() const;
  // s: the first tick of the held virtual grasp, or the physical grasp's trigger.
  double time_to_grasp() const { return time_to_grasp_; }
  double time_to_lift() const { return time_to_lift_; }  // s, the object reached lifted_height
  double max_displacement_before_grasp() const { return max_displacement_; }  // m
  // N: the largest contact force of any physics step before the grasp was triggered (a pad or
  // the hand's body on the object, the hand or fingers on a support or a neighbour): what a real arm's
  // collision detection would have felt while the hand was still approaching.
  double peak_contact_force_before_grasp() const { return peak_contact_force_; }
  bool knocked() const { return max_displacement_ > setup_.program.knock_distance; }
  double grasp_force() const { return grasp_force_; }  // N, smaller pad force at the hold's end
  bool standstill() const { return standstill_; }

 private:
  void end(Outcome outcome);
  bool pushed_away() const;
  bool both_pads(const StepFacts& f) const;

  JudgeSetup setup_;
  int lost_ticks_ = 1;
  int hold_ = 0, closed_ = 0, off_target_ = 0, undetected_ = 0, still_ = 0;
  double hold_start_ = kNaN;
  bool triggered_ = false, closed_grasp_ = false, holding_ = false, standstill_ = false;
  bool last_ok_ = false;  // the last tick's position and width were inside the rule
  bool table_hit_ = false;
  bool ended_ = false;
  Outcome outcome_ = Outcome::Timeout;
  double time_to_grasp_ = kNaN, time_to_lift_ = kNaN;
  double max_displacement_ = 0.0;
  double peak_contact_force_ = 0.0;
  double grasp_force_ = 0.0;
};

}  // namespace seegrasp::eval
