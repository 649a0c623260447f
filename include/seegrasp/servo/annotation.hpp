#pragma once
// The picture of one servo frame for a person: the camera image with the detection outline and
// the commanded motion, beside the controller's input and the target image.
//
//   +---------------------------------+----------+
//   | camera image                    | iconic   |
//   |  - the centre square the        | input    |
//   |    iconic image is cut from     +----------+
//   |  - detection: mask outline or   | target   |
//   |    box (green), its circle      | image    |
//   |    (yellow)                     |          |
//   |  - velocity in the image plane: +----------+
//   |    arrow from the centre (full  |
//   |    length = max_speed)          |
//   |  - forward component: bar at    |
//   |    the left edge (up = forward) |
//   |  - text: status / reason,       |
//   |    vx vy vz (m/s), width (m)    |
//   +---------------------------------+
// Camera frame: x right, y down, z forward (into the image), as the controller's commands are.
// Threading: pure function.
#include <opencv2/core.hpp>

#include "seegrasp/servo/servo_session.hpp"

namespace seegrasp::servo {

// `image` is the frame as given to process() (CV_8UC3, BGR); `target` the controller's target
// image (iconic size, 1 or 3 channels); `max_speed` (m/s) scales the arrow and the bar. Shows
// frame.steady when it is set (a still image), else frame.command. Returns a new BGR image of
// the frame's height and width + height / 2.
cv::Mat annotate(const cv::Mat& image, const ServoFrame& frame, const cv::Mat& target,
                 double max_speed);

}  // namespace seegrasp::servo
