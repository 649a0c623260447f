#pragma once
// The hand as its own camera sees it. A camera behind the fingers sees them: at the start of an
// approach the open fingers cover bands along the image's top and bottom (they open along the
// camera's y), and at the end the pads stand beside the object, hiding some of it when it is off
// the grasp axis. Here the fingers are the URDF's finger collision boxes (body and pad, the
// envelopes the physics uses) at their current opening:
//   the colour camera draws them as dark bodies (Franka's black fingers, grey pads) that hide the
//     object and the table and cast shadows on them;
//   the exact silhouette camera loses the object's pixels that a finger hides (occlude_mask), so
//     the detector and the iconic image work from what is visible.
// Not drawn (approximate): the hand's body behind the fingers' base. The camera sits on the
// hand's axis, where a real hand has its housing; we treat it as looking out through the palm,
// an idealised in-palm camera, so nothing nearer than the fingers' base is in the way.
//
// Frames: base frame for the bodies; base_T_camera the camera's pose (camera.hpp). Units: m.
// Threading: pure functions.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/color_camera.hpp"
#include "seegrasp/sim/kinematics.hpp"
#include "seegrasp/sim/object_shape.hpp"
#include "seegrasp/sim/robot_description.hpp"

namespace seegrasp::sim {

// What the colour camera draws of an object of `shape` at base_T_object (its own semi-axes,
// object_shape.hpp; the material left at its default).
VisibleBody visible_body(const ObjectShape& shape, const Eigen::Isometry3d& base_T_object);

// The finger looks: a dark anodised body and a slightly lighter rubber pad.
Material finger_material();
Material pad_material();

// Every box collision of `links` (link indices of `robot`) at its pose in `state`, as bodies of
// the colour camera; the box at each link's tip (the last in the URDF) gets the pad's material,
// the others the finger's. Throws ConfigError for a link index out of range.
std::vector<VisibleBody> link_bodies(const RobotDescription& robot, const KinematicState& state,
                                     const std::vector<int>& links);

// Takes out of `mask` (CV_8UC1 coverage, resolution^2, the object's exact silhouette from
// render_object_mask) what `occluders` hide of `object`: each covered pixel's coverage is scaled
// by the fraction of its 2 x 2 sample rays reaching the object on which no occluder lies in front
// of it (an edge pixel none of whose samples reaches the object: the fraction that meets no
// occluder nearer than the object's bounding sphere). Returns the number of pixels changed. Throws ConfigError for a mask of the wrong size or type, or a non-finite
// pose.
int occlude_mask(const PinholeCamera& camera, const Eigen::Isometry3d& base_T_camera,
                 const VisibleBody& object, const std::vector<VisibleBody>& occluders,
                 cv::Mat& mask);

}  // namespace seegrasp::sim
