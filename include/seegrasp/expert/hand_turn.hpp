#pragma once
// The expert turning the hand about the optical axis to the object's grasp axis while it
// approaches, the same rule for the demonstrations the generator records and for the expert
// evaluated in the loop (eval::ExpertPolicy).
//
// The yaw rate is a function of one number the image shows, the grasp axis's angle from the
// fingers' closing direction (sim::grasp_axis_angle, wrapped to the object's symmetry):
//   rate = max_rate * angle / sqrt(angle^2 + knee^2),
// proportional near zero (gain max_rate / knee, 1/s) and bending smoothly into max_rate far from
// it, so the command is smooth in the angle (the Controller's limiter then shapes it in time, as
// Eq. 2's profile shapes the approach). While the hand is still off the axis it stays open (the
// closing schedule is keyed to the width across the grasp axis; until the fingers face it the
// object is wider across them), and the last `hold_within` of the approach along the optical axis
// waits (open fingers turning there would sweep into the object's sides). Both are smooth too, so
// that the labels are a continuous function of what the image shows (a network cannot read a
// hard threshold on an angle from an ellipse of elongation 1.2): with
//   g = smoothstep(|angle|; aligned, 2 aligned)       0 lined up, 1 off the axis
//   h = smoothstep(z; hold_within, hold_within - 2 cm) 0 before the hold, 1 inside it
// (z the remaining approach along the optical axis), the opening is n + g (1 - n) and a forward
// vz is scaled by 1 - g h.
//
// Units: rad, rad/s, m. Pure functions.
#include <Eigen/Core>

#include "seegrasp/expert/expert_field.hpp"
#include "seegrasp/sim/object_shape.hpp"

namespace seegrasp::expert {

struct HandTurnConfig {
  double max_rate = 0.75;     // rad/s, > 0: within the Controller's max_yaw_rate (0.8)
  double knee = 0.15;         // rad, > 0
  double aligned = 0.1;       // rad, > 0: closer than this the hand closes and comes down
  double hold_within = 0.04;  // m, >= 0.02: along the optical axis before the goal
  // Throws ConfigError naming the field.
  void validate() const;
};

double expert_yaw_rate(double angle, const HandTurnConfig& config = {});

// Whether the turning expert turns for `object`: one with a grasp axis whose top view is at least
// `min_elongation` long (vision::IconicConfig::min_elongation), i.e. one whose direction the
// iconic ellipse shows at the goal. A box nearer square is drawn as a disc: its label must not
// turn by what the image does not show, and either of its sides fits the hand.
bool turns_for(const sim::ObjectShape& object, double min_elongation);

// Turns `command` (the expert's field at `camera_p_goal`, physical units) into the turning
// expert's and returns the yaw rate (rad/s, command.hpp's sign). A round object's angle is 0:
// the command is left as it was and the rate is 0.
double apply_hand_turn(ExpertCommand& command, double angle, const Eigen::Vector3d& camera_p_goal,
                       const HandTurnConfig& config = {});

}  // namespace seegrasp::expert
