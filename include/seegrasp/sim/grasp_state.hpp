#pragma once
// What the physical hand and the object are doing, as the simulator reports it after a physics
// step (World::gripper(), World::contacts()). Forces come from the engine's contact impulses
// divided by the step (only points at or inside contact distance that carried an impulse count).
//
// Units: m, m/s, N. Threading: plain values.

namespace seegrasp::sim {

struct GripperState {
  enum class Action {
    Idle,      // no command yet (fingers hold their width)
    Moving,    // move(width, speed): servoing to a width
    Grasping,  // grasp(width, speed, force): closing, then squeezing with the force
  };
  Action action = Action::Idle;
  double width = 0.0;         // m, between the pads
  double width_speed = 0.0;   // m/s, d width / dt (negative while closing)
  double target_width = 0.0;  // m, of the last move or grasp
  double force = 0.0;         // N, of the last grasp: each finger presses with it
  // grasp(): the fingers stopped (contact or fully closed), and whether they stopped inside the
  // grasp's epsilon window around its width (libfranka's success rule).
  bool stopped = false;
  bool grasped = false;
};

// Contacts during the last physics step.
struct ContactReport {
  double left_pad_force = 0.0;   // N, normal force between the left finger and the object
  double right_pad_force = 0.0;  // N, the same for the right finger
  double hand_object_force = 0.0;     // N, the hand's body (not the fingers) on the object
  double robot_support_force = 0.0;   // N, hand or fingers on the table, plate or pedestal
  double object_support_force = 0.0;  // N, the object on what it rests on
  double robot_neighbour_force = 0.0;  // N, hand or fingers on a neighbour (SceneConfig::neighbours)
  // The smaller of the two pad forces: the grasp force, 0 unless both pads touch.
  double grasp_force() const {
    return left_pad_force < right_pad_force ? left_pad_force : right_pad_force;
  }
};

}  // namespace seegrasp::sim
