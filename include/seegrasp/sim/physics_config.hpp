#pragma once
// The physical grasp's settings (docs/simulation.md, "Physical grasps"): the Franka Hand's
// actuation, the contact parameters, the object's material, and what the object rests on.
//
// Units: SI (m, kg, N, s). Friction coefficients are dimensionless; rolling and spinning friction
// are lever arms in metres (Bullet limits the rolling / spinning torque to coefficient x normal
// force). Bullet combines two bodies' coefficients at each contact: friction muA muB, rolling and
// spinning rA muB + rB muA.
// Threading: plain values.
#include <Eigen/Core>

namespace seegrasp::sim {

// The Franka Hand as its gripper interface drives it: move(width, speed) and grasp(width, speed,
// force) (World::move_gripper / World::grasp).
struct HandConfig {
  double max_speed = 0.1;   // m/s of width, > 0: the Franka Hand's gripper speed
  double max_force = 70.0;  // N, > 0: the largest grasp force accepted (Franka: 70 N continuous)
  // N, > 0: the force of each finger's motor during move(): what a finger pushes with when it meets
  // something on its way (the real hand aborts a blocked move; here it keeps pushing this hard).
  double move_force = 20.0;
  // s, > 0: move() approaches its target width as a first-order servo with this time constant
  // (speed-limited to the move's speed).
  double move_time_constant = 0.02;
  // Contact detection in grasp(): the fingers have stopped once |d width / dt| <= stall_speed for
  // stall_steps physics steps in a row (franka_gazebo's rule: 3 mm/s for 10 samples).
  double stall_speed = 0.003;  // m/s, > 0
  int stall_steps = 10;        // >= 1
  // grasp(width, ...) succeeds if the fingers stop within [width - epsilon_inner, width +
  // epsilon_outer] (libfranka's defaults).
  double epsilon_inner = 0.005;  // m, >= 0
  double epsilon_outer = 0.005;  // m, >= 0
  // Throws ConfigError naming the field.
  void validate() const;
};

// Contact parameters shared by every episode (their reasons: docs/simulation.md).
struct ContactConfig {
  double pad_friction = 1.0;             // the finger pads (rubber), > 0
  double pad_spinning_friction = 0.005;  // m, >= 0: torque about the pad's normal per newton
  double hand_friction = 0.5;            // the hand's and fingers' other faces, > 0
  double table_friction = 0.6;           // table, plate and pedestal, > 0
  // Friction anchors on the pads (Bullet's static-friction spring): a held object does not creep.
  bool friction_anchors = true;
  // Bullet's collision margin for boxes, cylinders and ellipsoids (taken from inside the shape:
  // surfaces stay exact), m, > 0.
  double collision_margin = 0.001;
  // Throws ConfigError naming the field.
  void validate() const;
};

// One object's material, drawn per episode.
struct ObjectMaterial {
  double mass = 0.2;       // kg, > 0 (the episodes draw 0.05-0.4)
  double friction = 0.8;   // > 0 (drawn 0.5-1.0)
  // m, >= 0: resistance to rolling (a fruit's soft skin: a ball pushed at 5 cm/s stops within a
  // few millimetres instead of rolling away for ever).
  double rolling_friction = 0.002;
  double spinning_friction = 0.0;  // m, >= 0
  // Throws ConfigError naming the field.
  void validate() const;
};

// What the object rests on.
struct SupportConfig {
  enum class Kind {
    Table,     // the scene's table plane (a static slab under it)
    Pedestal,  // a static column from the floor up to the object's underside (objects in the air)
    Plate,     // a kinematic plate carrying the object along the scene's path (moving targets);
               // it runs flush in a recess of the table, so its top is the table's surface
  };
  Kind kind = Kind::Table;
  // m, > 0: the column's radius. A ball sits on its rim: 18 mm holds a 25-35 mm ball against a
  // sideways push of about its weight and keeps the rim 7 mm or more below the pads' lower edge.
  double pedestal_radius = 0.018;
  double plate_side = 0.2;         // m, > 0: square plate
  double plate_thickness = 0.01;   // m, > 0
  // Throws ConfigError naming the field.
  void validate() const;
};

}  // namespace seegrasp::sim
