#pragma once
// What the detector saw this frame, on its way to the paper's iconic input (a white disc on
// black at the network's input size, vision/iconic.hpp).
//
// Detections are reduced to a circle here, when the Observation is made, and drawn into the
// Controller's own buffer during tick(), so a frame's mask or image can be reused as soon as its
// Observation exists, and from_mask/from_box/from_circle/none allocate nothing. from_iconic
// copies the image (one allocation, outside the tick).
//
// The factories never throw: data that cannot be turned into a detection (a mask that is not
// CV_8UC1 or is larger than kMaxMaskSide, a non-finite or negative box or radius, an image of an
// unsupported type or larger than any iconic image) gives an Observation that makes tick() return
// Fault with the reason, as the other bad-data cases do. Nothing is scanned or copied before its
// size has been checked, so a huge cv::Mat header costs nothing.
//
// Pixel coordinates follow vision/circle.hpp: x right, y down, integers at pixel centres; a
// source image that is not square is centre-cropped to a square before scaling.
// Threading: a value type; an Observation may be made in one thread and ticked in another.
#include <opencv2/core.hpp>

#include "seegrasp/vision/circle.hpp"

namespace seegrasp::control {

class Observation {
 public:
  enum class Kind {
    None,     // no detection
    Circle,   // a circle in a source image (from a mask, a box or a circle)
    Iconic,   // an iconic image given as is
    Invalid,  // data that cannot be used (reason() says why): tick() reports Fault
  };

  // Largest mask side accepted (px): far beyond any camera served at 25 Hz (a 16384 x 16384 scan
  // takes ~0.1 s), and well inside the range where the mask's integer moments are exact.
  static constexpr int kMaxMaskSide = 16384;
  // Largest iconic image side (vision::IconicConfig allows up to 4096): a larger image can never
  // be the model's input, so from_iconic refuses it without copying it.
  static constexpr int kMaxIconicSide = 4096;

  // A segmentation mask, CV_8UC1 at the camera image's size. With MaskEncoding::Binary (the
  // default) any non-zero pixel is the object; with Coverage the value is the pixel's coverage
  // 0..255 (the simulator's anti-aliased masks). The object's centroid and equal-area radius
  // make the disc. A mask without object pixels is None ("no detection: empty mask").
  static Observation from_mask(const cv::Mat& mask,
                               vision::MaskEncoding encoding = vision::MaskEncoding::Binary);
  // A detector's box (px, in an image of size `image`): its centre and the equal-area radius
  // sqrt(width * height) / 2 (vision::circle_from_box).
  static Observation from_box(const cv::Rect2d& box, cv::Size image);
  // A circle (px) in an image of size `image`.
  static Observation from_circle(cv::Point2d centre, double radius, cv::Size image);
  // The same with the detection's elongation and direction (vision::Circle), which a model drawing
  // ellipses (ModelSetup::iconic_shape) sees; a non-finite one or an elongation below 1 is an
  // invalid detection.
  static Observation from_circle(const vision::Circle& circle, cv::Size image);
  // An image that is already iconic: CV_8UC1 or CV_8UC3 (equal channels, as vision renders
  // them), exactly the model's input size (Controller::iconic_config()). Copied.
  static Observation from_iconic(const cv::Mat& image);
  // No detection this frame.
  static Observation none();

  Kind kind() const { return kind_; }
  bool has_detection() const { return kind_ == Kind::Circle || kind_ == Kind::Iconic; }
  // Why an observation is None or Invalid (static text); "detection" otherwise.
  const char* reason() const { return reason_; }
  // For Kind::Circle: the circle and the size of the image it is in.
  const vision::Circle& circle() const { return circle_; }
  cv::Size source_size() const { return source_; }
  // For Kind::Iconic: the image (the Observation's own copy).
  const cv::Mat& iconic() const { return iconic_; }

 private:
  friend class AsyncController;  // makes the "no camera frame" observation
  static Observation invalid(const char* reason);
  static Observation circle_in(const vision::Circle& circle, cv::Size image);

  Kind kind_ = Kind::None;
  const char* reason_ = "no detection";
  vision::Circle circle_;
  cv::Size source_;
  cv::Mat iconic_;
};

}  // namespace seegrasp::control
