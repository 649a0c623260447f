#pragma once
// Everything that finds the object in a camera frame, behind one interface:
//
//   CameraFrame (colour image; in simulation also the exact mask)
//     -> Detector::detect -> DetectorResult (a mask or a box, or nothing, and why)
//     -> DetectorResult::circle()   the circle the iconic image is drawn from (vision/circle.hpp)
//     -> (optionally DetectionNoise) -> control::Observation::from_circle
//
// Implementations: ExactMaskDetector (the simulator's silhouette, today's evaluation path),
// HsvDetector (colour segmentation, vision/hsv_detector.hpp) and, in the separate library
// seegrasp::vision_dnn, OnnxDetector (a YOLO-style network through OpenCV's dnn module), which
// the controller never links.
//
// Pixel coordinates follow vision/circle.hpp. Threading: a Detector keeps per-stream state (the
// previous detection, scratch buffers): one per camera stream, used by one thread at a time.
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/color_segmentation.hpp"

namespace seegrasp::vision {

struct CameraFrame {
  cv::Mat image{};                         // CV_8UC3 in `order`; may be empty for ExactMaskDetector
  ChannelOrder order = ChannelOrder::Bgr;  // channel order of `image`
  // Simulation only: the object's exact silhouette, CV_8UC1 coverage 0..255 at the image's size
  // (sim's renderers). Empty on a robot.
  cv::Mat exact_mask{};
  // The frame's size: the image's, or the exact mask's when there is no image.
  cv::Size size() const { return image.empty() ? exact_mask.size() : image.size(); }
};

enum class DetectionKind {
  None,  // nothing found (reason() says why)
  Mask,  // a segmentation mask
  Box,   // a bounding box
};

struct DetectorResult {
  DetectionKind kind = DetectionKind::None;
  // Mask: CV_8UC1 at the frame's size, encoded as `encoding`. It is the detector's own buffer,
  // valid until its next detect() call: copy it to keep it.
  cv::Mat mask{};
  MaskEncoding encoding = MaskEncoding::Binary;
  // Box: the detector's box; Mask: the bounding box of the mask's blob. px, vision/circle.hpp.
  cv::Rect2d box{};
  double score = 1.0;  // the detector's confidence, in [0, 1] (1 for masks)
  int class_id = -1;   // the network's class for a box; -1 otherwise
  // Static text: "detected", or why nothing was found ("no pixel in the HSV range", ...).
  const char* reason = "no detection";

  bool found() const { return kind != DetectionKind::None; }
  // The circle of the detection: the mask's coverage-weighted centroid and equal-area radius, or
  // the box's circle (circle_from_box). std::nullopt for None or an empty mask.
  std::optional<Circle> circle() const;
};

// "none", "mask", "box" (for reports and the Python package).
const char* detection_kind_name(DetectionKind kind);

class Detector {
 public:
  virtual ~Detector() = default;
  // Finds the object in one frame. "Not found" is a result, not an exception; throws ConfigError
  // only for a frame this detector cannot read at all (no image, wrong type).
  virtual DetectorResult detect(const CameraFrame& frame) = 0;
  // Forgets what the previous frames showed (a new episode, another video).
  virtual void reset() {}
  // Starts the track at a point (px), as if the previous frame's detection had been there: a
  // user pointing at the object among look-alikes. No effect on detectors that do not track.
  virtual void track_from(cv::Point2d /*point*/) {}
  // A short description for logs and reports, e.g. "hsv:5,25,120,60".
  virtual std::string describe() const = 0;
};

// The simulator's exact silhouette: CameraFrame::exact_mask as a coverage mask. What evaluation
// used before it had a camera image; kept for labels and comparisons.
class ExactMaskDetector final : public Detector {
 public:
  // Throws ConfigError if the frame has no exact mask or it is not CV_8UC1.
  DetectorResult detect(const CameraFrame& frame) override;
  std::string describe() const override { return "exact"; }
};

}  // namespace seegrasp::vision
