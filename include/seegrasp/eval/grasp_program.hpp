#pragma once
// What an integrator's program does once the visual servo has brought the hand to the object, and
// how the physical episode is judged (docs/evaluation.md, "Physical grasps").
//
//   approach   the controller's own width while approaching (the fingers follow the 1 kHz
//              filter's width through move(width, max_width_speed));
//   trigger    the controller converged; with a moving object also once its commanded width has
//              stayed at the object's width (within SuccessCriteria::width_tolerance) for
//              SuccessCriteria::hold_ticks ticks: the controller has closed the hand itself (an
//              object faster than the stop speed never lets the stop rule latch);
//   grasp      the hand grasps: grasp(object width, grasp_speed, grasp_force), until the fingers
//              stop, while the servo keeps ticking (a converged controller holds still; one
//              tracking a moving object keeps the hand with it);
//   lift       the arm rises lift_height straight up (base +z) at lift_speed through the same
//              jerk-limited filter, then holds still for hold_s.
// Outcomes (every episode gets one): lifted (the object's centre at least lifted_height above its
// resting height at the end of the hold, touching both pads); fingers in table (the hand or a
// finger pressed on the table, plate or pedestal with more than support_touch_force before the
// lift: the episode stops there, as a robot's collision reflex would); missed (the fingers stopped
// without both pads on the object: closed on air); slipped (held when the fingers stopped, not at
// the end); knocked (the object was pushed more than knock_distance from where it would have been
// before the grasp closed, and was not lifted); collision reflex (with collision_reflex_force set:
// a pad or the hand's body pushed the object or a neighbour harder than that before the grasp was
// triggered, and the arm stopped, as a Franka's collision detection stops it); lost target;
// timeout (no trigger in max_time_s).
// Whether or not it was lifted, an episode that pushed the object that far counts in knocked_rate.
//
// Units: m, m/s, N, s. Threading: plain values.
#include <optional>

namespace seegrasp::eval {

struct GraspProgram {
  double grasp_force = 20.0;  // N, each pad's squeeze (the Franka Hand: up to 70 N continuous)
  double grasp_speed = 0.1;   // m/s of width
  double grasp_timeout_s = 1.0;  // s: the fingers must have stopped by then (else: missed)
  double lift_height = 0.10;  // m
  double lift_speed = 0.05;   // m/s
  double hold_s = 2.0;        // s, still after the lift
  double lifted_height = 0.08;  // m: the object's rise that counts as lifted, <= lift_height
  double knock_distance = 0.01;  // m: a push farther than this before the grasp closed is a knock
  // N: a contact of the hand with a support above this is "fingers in table" (light grazes under
  // it are the contact solver's, not a collision).
  double support_touch_force = 0.5;
  // N: a pad "touches" the object above this normal force.
  double pad_touch_force = 0.5;
  // N: a pad or the hand's body pressing on the object or a neighbour harder than this before the
  // grasp is triggered stops the arm ("collision reflex"). Unset: no reflex (the default until
  // the approach suits cans and boxes: at 20 N it would stop most of their episodes).
  std::optional<double> collision_reflex_force{};
  // Throws ConfigError naming the field.
  void validate() const;
};

}  // namespace seegrasp::eval
