#include "seegrasp/eval/grasp_judge.hpp"

#include <algorithm>
#include <optional>
#include <cmath>

namespace seegrasp::eval {

GraspJudge::GraspJudge(const JudgeSetup& setup) : setup_(setup) {
  setup_.rule.validate();
  setup_.program.validate();
  lost_ticks_ = std::max(1, static_cast<int>(std::ceil(setup_.rule.lost_target_s / setup_.period)));
}

void GraspJudge::end(Outcome outcome) {
  if (ended_) return;
  ended_ = true;
  outcome_ = outcome;
}

bool GraspJudge::both_pads(const StepFacts& f) const {
  return std::min(f.left_pad_force, f.right_pad_force) > setup_.program.pad_touch_force;
}

bool GraspJudge::on_tick(const ApproachTick& t) {
  if (ended_ || triggered_) return true;
  const SuccessCriteria& rule = setup_.rule;
  const bool width_ok = std::abs(t.width - setup_.object_width) <= rule.width_tolerance;
  const bool position_ok = t.position_error <= setup_.position_tolerance;
  last_ok_ = width_ok && position_ok;
  undetected_ = t.status == control::Status::NoTarget ? undetected_ + 1 : 0;
  if (setup_.physical && !setup_.precision) {
    // Grasp at convergence; with a moving object also once the controller has closed the hand
    // itself (its width has stayed at the object's for hold_ticks): one faster than the stop
    // speed never lets the stop rule latch.
    closed_ = width_ok && setup_.judge_while_tracking ? closed_ + 1 : 0;
    if (t.converged || closed_ >= rule.hold_ticks) {
      triggered_ = true;
      time_to_grasp_ = t.time;
      return true;
    }
  } else if (!setup_.precision) {
    // Judged at convergence (the arm stopping, the gripper closed); with a moving object also
    // while tracking: one faster than the stop speed never lets the stop rule latch.
    const bool judged = t.converged || setup_.judge_while_tracking;
    hold_ = judged && position_ok && width_ok ? hold_ + 1 : 0;
    if (hold_ == 1) hold_start_ = t.time;
    off_target_ = t.converged && width_ok && !position_ok ? off_target_ + 1 : 0;
    if (hold_ >= rule.hold_ticks) {
      time_to_grasp_ = hold_start_;
      end(t.converged ? Outcome::Grasped : Outcome::GraspedTracking);
      return true;
    }
    if (off_target_ >= rule.hold_ticks) {
      end(Outcome::ConvergedOffTarget);
      return true;
    }
  }
  if (undetected_ >= lost_ticks_) {
    end(pushed_away() ? Outcome::Knocked : Outcome::LostTarget);
    return true;
  }
  if (setup_.precision) {
    still_ = t.camera_moved < rule.standstill_speed * setup_.period ? still_ + 1 : 0;
    // Standing still with the object in view (a lost target also stops the arm: not the same).
    if (still_ >= rule.standstill_ticks && undetected_ == 0) {
      standstill_ = true;
      end(Outcome::Standstill);
      return true;
    }
  }
  return false;
}

bool GraspJudge::on_step(const StepFacts& f) {
  if (ended_) return true;
  if (!triggered_) {
    peak_contact_force_ = std::max({peak_contact_force_, f.left_pad_force, f.right_pad_force,
                                    f.hand_object_force, f.robot_support_force,
                                    f.neighbour_force});
  }
  if (!closed_grasp_) {
    max_displacement_ = std::max(max_displacement_, f.displacement);
    if (f.robot_support_force > setup_.program.support_touch_force) {
      end(Outcome::TableCollision);
      return true;
    }
  }
  const std::optional<double>& reflex = setup_.program.collision_reflex_force;
  if (!triggered_ && reflex &&
      std::max({f.left_pad_force, f.right_pad_force, f.hand_object_force, f.neighbour_force}) >
          *reflex) {
    end(Outcome::CollisionReflex);
    return true;
  }
  if (holding_ && std::isnan(time_to_lift_) && f.rise >= setup_.program.lifted_height) {
    time_to_lift_ = f.time;
  }
  return false;
}

void GraspJudge::on_grasp_closed(const StepFacts& f, bool stopped) {
  if (ended_) return;
  closed_grasp_ = true;
  if (stopped && both_pads(f)) {
    holding_ = true;
    return;
  }
  end(knocked() ? Outcome::Knocked : Outcome::Missed);
}

void GraspJudge::on_hold_end(const StepFacts& f) {
  if (ended_) return;
  grasp_force_ = std::min(f.left_pad_force, f.right_pad_force);
  if (f.rise >= setup_.program.lifted_height && both_pads(f)) {
    end(Outcome::Lifted);
  } else {
    end(knocked() ? Outcome::Knocked : Outcome::Slipped);
  }
}

void GraspJudge::on_timeout() { end(pushed_away() ? Outcome::Knocked : Outcome::Timeout); }

bool GraspJudge::pushed_away() const {
  // A physical object pushed beyond the knock distance before any grasp closed: what follows (a
  // can rolling out of view, a controller chasing it until the time is up) is the push's doing.
  return setup_.physical && !setup_.precision && !closed_grasp_ && knocked();
}

void GraspJudge::apply_table_clearance(double clearance) {
  if (success() && !setup_.physical && clearance < setup_.rule.table_clearance) {
    outcome_ = Outcome::TableCollision;
    table_hit_ = true;
  }
}

bool GraspJudge::success() const {
  if (table_hit_) return false;
  if (setup_.precision) return outcome_ == Outcome::Standstill && last_ok_;
  if (setup_.physical) return outcome_ == Outcome::Lifted;
  return outcome_ == Outcome::Grasped || outcome_ == Outcome::GraspedTracking;
}

}  // namespace seegrasp::eval
