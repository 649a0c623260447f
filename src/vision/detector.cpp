#include "seegrasp/vision/detector.hpp"

#include <opencv2/imgproc.hpp>

#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {

std::optional<Circle> DetectorResult::circle() const {
  switch (kind) {
    case DetectionKind::None:
      return std::nullopt;
    case DetectionKind::Mask:
      return circle_from_mask(mask, encoding);
    case DetectionKind::Box:
      return circle_from_box(box);
  }
  return std::nullopt;
}

DetectorResult ExactMaskDetector::detect(const CameraFrame& frame) {
  if (frame.exact_mask.empty() || frame.exact_mask.type() != CV_8UC1) {
    throw ConfigError(
        "ExactMaskDetector: the frame has no exact mask (CV_8UC1 coverage): only the simulator "
        "provides one; use a colour-image detector (hsv, onnx) on camera images");
  }
  DetectorResult r;
  r.mask = frame.exact_mask;
  r.encoding = MaskEncoding::Coverage;
  const cv::Rect box = cv::boundingRect(frame.exact_mask);
  if (box.empty()) {
    r.reason = "the object is not in view";
    return r;
  }
  r.kind = DetectionKind::Mask;
  r.box = cv::Rect2d(box.x - 0.5, box.y - 0.5, box.width, box.height);
  r.reason = "detected";
  return r;
}

const char* detection_kind_name(DetectionKind kind) {
  switch (kind) {
    case DetectionKind::None:
      return "none";
    case DetectionKind::Mask:
      return "mask";
    case DetectionKind::Box:
      return "box";
  }
  return "?";
}

}  // namespace seegrasp::vision
