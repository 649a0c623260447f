#pragma once
// When a closed-loop episode counts as a grasp (docs/evaluation.md, "Success").
//
// The gripper is virtual (paper §4.2.1: not simulated), so success is a geometric statement about
// the moment the fingers would hold the ball:
//   1. position: |ball centre - grasp point| <= position_tolerance_fraction x R. The fingers close
//      along the camera's y axis; an offset e of the ball from the grasp point moves the contact
//      normals off the line between the pads by asin(e / R): R / 4 keeps them within 14.5 deg,
//      inside the friction cone of any pad with mu >= 0.26 (rubber on fruit: ~0.5), and inside
//      the Franka pad's half-breadth of 10 mm across the closing direction for R <= 40 mm.
//   2. width: the commanded width is the object's, |w - w_s| <= width_tolerance (w_s = 2 R).
//   3. held: 1 and 2 for hold_ticks consecutive control ticks after the controller converged
//      (the arm stopping, the fingers closed, the ball staying between them). In the dynamic
//      scenario also without convergence: a ball that keeps moving faster than stop_speed never
//      lets the stop rule latch, but fingers closed at its width around it hold it all the same
//      (outcome "grasped while tracking").
//   4. clearance (ball on a table): at that moment the virtual fingertips -- the Franka finger
//      boxes of the URDF (finger_thickness along the closing axis, finger_breadth across it),
//      inner faces at +-w/2 from the grasp point, tips finger_tip_depth past it along the optical
//      axis -- lie at least table_clearance above the (possibly tilted) table.
//
// Threading: plain values and pure functions.
#include <Eigen/Geometry>

#include "seegrasp/sim/scene.hpp"

namespace seegrasp::eval {

struct SuccessCriteria {
  double position_tolerance_fraction = 0.25;  // of the ball radius, in (0, 1]
  double width_tolerance = 0.001;             // m, > 0
  int hold_ticks = 5;                         // >= 1 (0.2 s at 25 Hz)
  double finger_tip_depth = 0.010;  // m, >= 0: fingertips past the grasp point (Franka pads ~20 mm)
  double finger_thickness = 0.020;  // m, > 0: the URDF finger box along the closing axis
  double finger_breadth = 0.020;    // m, > 0: across the closing axis
  double table_clearance = 0.0;     // m, >= 0: required gap between fingertips and table
  // s, > 0: an episode with no detection for this long ends as "lost the target".
  double lost_target_s = 1.0;
  // Precision protocol: the arm stands still once the camera moved less than standstill_speed
  // x period per tick for standstill_ticks ticks in a row.
  double standstill_speed = 0.0005;  // m/s, > 0
  int standstill_ticks = 10;         // >= 1
  // Throws ConfigError naming the field.
  void validate() const;

  // The position tolerance for a ball of `radius` (m).
  double position_tolerance(double radius) const {
    return position_tolerance_fraction * radius;
  }
};

// The smallest signed distance (m, positive above the surface) of the virtual fingertips' corners
// to `table`, for the camera at `base_T_camera` (fingers close along its y axis, optical axis z),
// the grasp point `base_p_grasp` and the finger opening `width` (m). Only the
// tip corners are tested: the fingers run back toward the camera from them, which rises away
// from any table the camera looks down at (normal . -z_camera >= 0).
double fingertip_table_clearance(const SuccessCriteria& criteria,
                                 const Eigen::Isometry3d& base_T_camera,
                                 const Eigen::Vector3d& base_p_grasp, double width,
                                 const sim::TableConfig& table);

}  // namespace seegrasp::eval
