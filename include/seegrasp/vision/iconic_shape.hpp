#pragma once
// What the iconic image draws of a detection, as a plain value that model files record
// (nn::ModelSetup::iconic_shape) without pulling in OpenCV.
//   Disc:    the paper's disc (centre and equal-area radius); every model before orientation.
//   Ellipse: the disc for a round silhouette, and for one at least IconicConfig::min_elongation
//            long the ellipse of the same area, centre and second moments (Circle::elongation,
//            angle), so that the network can see which way a box or a lying can lies. The
//            threshold keeps near-round silhouettes a disc: a ball seen off the optical axis
//            projects as an ellipse of elongation 1/cos(off-axis angle), 1.10 at 25 degrees, and
//            its grasp has no direction to show.
//
// C++17 (reachable from the controller's headers).
#include <cstdint>
#include <string>

#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {

enum class IconicShape : std::uint8_t { Disc, Ellipse };

// "disc" | "ellipse"
inline const char* iconic_shape_name(IconicShape shape) {
  return shape == IconicShape::Ellipse ? "ellipse" : "disc";
}

// Throws ConfigError naming `where` and the allowed names.
inline IconicShape parse_iconic_shape(const std::string& name, const std::string& where) {
  if (name == "disc") return IconicShape::Disc;
  if (name == "ellipse") return IconicShape::Ellipse;
  throw ConfigError(where + " = \"" + name + "\": expected disc or ellipse");
}

}  // namespace seegrasp::vision
