#pragma once
// Which way the fingers should close on an object, as the camera sees it: the angle in the image
// from the fingers' closing direction (the camera's y axis: the Franka Hand's fingers move along
// the hand's y, and the camera is mounted with its y along them) to the object's grasp axis,
// wrapped to the object's symmetry about its upright axis.
//
// The grasp axis of a box is across its narrower horizontal side (the fingers squeeze the thin
// dimension); a box whose two horizontal sides are within 5% of each other is square for this
// purpose (symmetry a quarter turn). A lying cylinder's is across its axis, level (a half turn).
// Spheres, apples and upright cylinders are round seen from above: any closing direction is as
// good, so there is no angle (std::nullopt).
//
// The angle is what the image shows: the grasp axis projected into the image plane, its image
// angle (atan2(y, x) in the image's own axes, x right, y down) minus the closing direction's
// (pi/2), wrapped into (-pi/2, pi/2] (box) or (-pi/4, pi/4] (square box). Turning the camera by
// +psi about its optical axis (command.hpp's sign) turns the image's content by -psi, so a yaw
// rate of the angle's sign reduces it.
//
// Units: rad. Threading: pure function.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "seegrasp/sim/object_shape.hpp"

namespace seegrasp::sim {

// Whether the shape has a grasp axis of its own (a box, a lying cylinder), whatever its pose.
bool has_grasp_axis(const ObjectShape& shape);

// `camera_R_object`: the object's axes in the camera frame (z of the object up, as it rests).
// nullopt for a round object, or for a grasp axis seen end-on (within 0.1 rad of the optical
// axis, where the image shows no direction).
std::optional<double> grasp_axis_angle(const ObjectShape& shape,
                                       const Eigen::Matrix3d& camera_R_object);

// The image angle of any direction `camera_axis` (camera frame) from the fingers' closing
// direction, as grasp_axis_angle measures a grasp axis: wrapped into (-pi/2, pi/2] (a direction
// and its opposite are one closing line); nullopt within 0.1 rad of the optical axis.
std::optional<double> closing_line_angle(const Eigen::Vector3d& camera_axis);

// The closing line through the object that keeps the fingers farthest from its neighbours: the
// horizontal unit vector (base frame, z up) whose line makes the largest smallest angle with the
// directions from the object's centre to the neighbours' (1 degree steps). For a round object in
// clutter, a grasp planner's choice from where the neighbours stand. nullopt without neighbours.
std::optional<Eigen::Vector3d> clearest_closing_line(const Eigen::Vector3d& base_p_object,
                                                     const std::vector<Eigen::Vector3d>& base_p_neighbours);

// Where the fingers close on the object (object frame, m): its centre, or for an object that
// stands tall (an upright can or box whose top is more than kGraspDepthBelowTop above its centre)
// that depth below its top, on its upright axis. The palm sits 43.4 mm above the pads' centre
// (docs/simulation.md), so a centre grasp of a can taller than 87 mm puts the palm on its lid;
// a fixed depth below the top clears it for any height, and the camera, which sees the top, sees
// the same thing at the goal for every height of a given width. Round objects and lying
// cylinders (top at most one radius, 35 mm, above the centre) are grasped at the centre.
inline constexpr double kGraspDepthBelowTop = 0.025;
Eigen::Vector3d grasp_point(const ObjectShape& shape);

// The object's width across the fingers once they close along its grasp axis (m): a box's
// narrower horizontal side; for a round object its width across the camera's y.
double grasp_axis_width(const ObjectShape& shape, const Eigen::Matrix3d& camera_R_object);

}  // namespace seegrasp::sim
