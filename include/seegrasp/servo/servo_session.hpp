#pragma once
// The integrator's bench test: a detector and the Controller run frame by frame on real camera
// images, reporting what the robot would be commanded, before the robot moves
// (`seegrasp servo`, docs/perception.md).
//
//   frame (BGR) -> Detector -> its circle -> control::Observation::from_circle
//     -> Controller::tick(observation, dt) -> Command (camera-frame velocity, width, status)
//
// For a still image, settle() goes on ticking on the same observation until the command stops
// changing: what the controller commands once its motion limiter has converged on that frame
// (from rest, the first tick's command is only the limiter's first step), so the user sees the
// direction and speed the policy wants, or that it stops (Converged) at the target size.
//
// Threading: a ServoSession is used by one thread. Allocation: process() copies the detection
// mask and the controller's input for the report (this is a bench tool, not the control tick).
#include <memory>
#include <opencv2/core.hpp>
#include <optional>

#include "seegrasp/control/command.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/detector.hpp"

namespace seegrasp::servo {

struct ServoFrame {
  int index = 0;        // 0, 1, ... in the order frames were processed
  double time_s = 0.0;  // s since the first frame (the sum of the dt given)
  // What the detector reported.
  vision::DetectionKind kind = vision::DetectionKind::None;
  const char* detection_reason = "no detection";
  std::optional<vision::Circle> circle;  // px, source image
  cv::Rect2d box{};                      // px (Box: the detector's; Mask: the blob's)
  double score = 0.0;
  int class_id = -1;
  cv::Mat mask{};            // Mask: a copy of the detector's mask (CV_8UC1); empty otherwise
  control::Command command;  // what the controller commanded for this frame
  cv::Mat input{};           // the controller's input (iconic image) for this frame, a copy
  std::optional<control::Command> steady;  // settle()'s result, when it was asked for
  int settle_ticks = 0;                    // ticks settle() ran
};

class ServoSession {
 public:
  // Takes the controller (Controller::load(model, config)) and the detector. Throws ConfigError
  // if `detector` is null.
  ServoSession(control::Controller controller, std::unique_ptr<vision::Detector> detector);

  // One frame (CV_8UC3 in `order`), `dt` s after the previous one (the first: the controller's
  // period is a good value). Throws ConfigError for an image the detector cannot read.
  ServoFrame process(const cv::Mat& image, double dt,
                     vision::ChannelOrder order = vision::ChannelOrder::Bgr);

  // Ticks on the last frame's observation every controller period until two consecutive
  // commands agree (velocity within 1e-6 m/s, width within 1e-7 m) or `max_ticks`; stores the
  // settled command in `frame.steady`. The controller's state moves on with it: call it on the
  // last frame of a sequence (a still image).
  void settle(ServoFrame& frame, int max_ticks = 500);

  // A new sequence: the controller at rest with the gripper open, the detector's track dropped.
  void reset();

  const control::Controller& controller() const { return controller_; }
  const vision::Detector& detector() const { return *detector_; }
  vision::Detector& detector() { return *detector_; }

 private:
  control::Controller controller_;
  std::unique_ptr<vision::Detector> detector_;
  control::Observation last_;
  int frames_ = 0;
  double time_ = 0.0;
};

}  // namespace seegrasp::servo
