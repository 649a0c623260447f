#pragma once
// What a model was trained for, recorded in its file (metadata keys in docs/model_format.md,
// "Setup") so that a controller takes it from there instead of from defaults that may differ.
//
// The network sees two images and outputs a velocity and a normalised width n. What those mean
// on a robot depends on how the training data were made:
//   - the width label: n = 1 stands for the gripper opened to gripper_max_width (w_max), n = 0
//     for the fingers closed to the object's width w_s; a controller commands
//     w_s + n (w_max - w_s). A controller with another w_max closes on another scale than the
//     one the network learned.
//   - the object's width w_s: its extent between the pads when held (a ball's diameter 2R).
//   - the target image: the disc the network drives the current image toward. A controller must
//     render the same disc (target_radius_fraction of the image side).
//   - the camera's field of view: with the target disc it sets the distance at which the object
//     fills the target (sim::grasp_distance), i.e. where the hand stops. A camera with another
//     FOV stops at another distance. A range when the training data drew the FOV per
//     demonstration (min = max for a fixed camera).
//   - whether the target follows the camera: by default the target disc is one image for every
//     camera, so the stopping distance changes with the FOV. A model trained with per-camera
//     targets (target_reference_fov_deg > 0) saw each camera's own image of the object at one
//     fixed mount: the disc scales with the focal length, and the hand stops where a camera of
//     the reference FOV with target_radius_fraction would. Its controller needs the disc of the
//     camera it runs on (vision::target_for_camera, or a target observation taken at the grasp).
// The input size, pixel format and label normalisation are recorded too, by Architecture and
// LabelNormalization.
//
// The defaults are what every model file written before the setup was recorded was trained with
// (the generator's defaults then); Controller::load assumes them for such a file, with a warning.
//
// Threading: plain values. C++17 (reachable from the controller's headers).
#include <string>
#include <string_view>

#include "seegrasp/vision/iconic_shape.hpp"

namespace seegrasp::nn {

// How the width output is defined. One definition so far; recorded so that a model trained on
// another one is refused rather than misread.
enum class WidthLabel {
  OpeningFraction,  // n = (w - w_s) / (w_max - w_s): 1 open at w_max, 0 closed to w_s
};

// What the object's width w_s (ControllerConfig::object_width) measures.
enum class ObjectWidth {
  ExtentBetweenPads,  // the object's extent along the fingers' closing direction (2R for a ball)
};

struct ModelSetup {
  double gripper_max_width = 0.10;  // m, > 0: the opening n = 1 stands for
  WidthLabel width_label = WidthLabel::OpeningFraction;
  ObjectWidth object_width = ObjectWidth::ExtentBetweenPads;
  // deg, in (0, 180), min <= max: the camera FOV (full angle across the square image) of the
  // training images, or the range it was drawn from.
  double camera_fov_deg_min = 70.0;
  double camera_fov_deg_max = 70.0;
  // The target disc's radius as a fraction of the image side, in (0, 0.5]
  // (vision::TargetImageConfig::radius_fraction).
  double target_radius_fraction = 113.0 / 480.0;
  // deg, 0 or in (0, 180): 0 = the target disc above for every camera (the paper's fixed target);
  // > 0 = per-camera targets, target_radius_fraction being the disc at this FOV.
  double target_reference_fov_deg = 0.0;

  // (vision::target_for_camera gives the disc of another camera.)
  bool per_camera_target() const { return target_reference_fov_deg > 0.0; }

  // The camera mount of the training data: 0 = set per object to its stopping distance (every
  // model before the bracket; the target above for every object); > 0 = one bracket this far
  // behind the TCP (m, at most 0.3), each demonstration's target the disc of its object's size
  // class: size_classes (>= 1) equal classes over [size_min, size_max] (m, 0 < min <= max). A
  // controller then draws the class's disc (sim::target_at_distance) and sets it as the target.
  double bracket_reach = 0.0;
  int size_classes = 1;
  double size_min = 0.0, size_max = 0.0;
  bool bracket() const { return bracket_reach > 0.0; }

  // What the iconic images of the training data drew (vision/iconic_shape.hpp); a controller
  // draws the same. Disc for every model before orientation (metadata "iconic_shape" absent).
  vision::IconicShape iconic_shape = vision::IconicShape::Disc;
  double min_elongation = 1.15;  // Ellipse: the least elongation drawn as one, in [1, 20]

  // Throws ConfigError naming the field: "ModelSetup.gripper_max_width = -1: expected ...".
  void validate() const;

  // One line for logs and `seegrasp inspect`: "gripper_max_width 0.1 m (n = 1), width label
  // opening_fraction, object width extent_between_pads, camera FOV 70 deg, target disc radius
  // 0.2354 x image side" (", per camera: at 70 deg" when the target follows the camera).
  std::string to_string() const;

  bool operator==(const ModelSetup& other) const;
  bool operator!=(const ModelSetup& other) const { return !(*this == other); }
};

std::string_view width_label_name(WidthLabel label);    // "opening_fraction"
std::string_view object_width_name(ObjectWidth width);  // "extent_between_pads"
// Throw ConfigError naming `where` and the allowed names.
WidthLabel parse_width_label(std::string_view name, std::string_view where);
ObjectWidth parse_object_width(std::string_view name, std::string_view where);

}  // namespace seegrasp::nn
