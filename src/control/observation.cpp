#include "seegrasp/control/observation.hpp"

#include <cmath>

static_assert(seegrasp::control::Observation::kMaxMaskSide == 16384, "update the reason text");
static_assert(seegrasp::control::Observation::kMaxIconicSide == 4096, "update the reason text");

namespace seegrasp::control {

Observation Observation::none() { return Observation{}; }

Observation Observation::invalid(const char* reason) {
  Observation o;
  o.kind_ = Kind::Invalid;
  o.reason_ = reason;
  return o;
}

Observation Observation::circle_in(const vision::Circle& circle, cv::Size image) {
  // Checked here rather than left to the renderer, so that the reason names what was wrong.
  if (!std::isfinite(circle.centre.x) || !std::isfinite(circle.centre.y) ||
      !std::isfinite(circle.radius) || circle.radius < 0.0) {
    return invalid("invalid detection: non-finite or negative circle");
  }
  if (image.width <= 0 || image.height <= 0) return invalid("invalid detection: empty image size");
  Observation o;
  o.kind_ = Kind::Circle;
  o.reason_ = "detection";
  o.circle_ = circle;
  o.source_ = image;
  return o;
}

Observation Observation::from_mask(const cv::Mat& mask, vision::MaskEncoding encoding) {
  if (mask.empty()) return invalid("invalid mask: empty (0x0) image");
  if (mask.type() != CV_8UC1) return invalid("invalid mask: not CV_8UC1");
  if (mask.rows > kMaxMaskSide || mask.cols > kMaxMaskSide) {
    return invalid("invalid mask: larger than 16384 px on a side");
  }
  const std::optional<vision::Circle> circle = vision::circle_from_mask(mask, encoding);
  if (!circle) {
    Observation o;
    o.reason_ = "no detection: empty mask";
    return o;
  }
  return circle_in(*circle, mask.size());
}

Observation Observation::from_box(const cv::Rect2d& box, cv::Size image) {
  if (!std::isfinite(box.x) || !std::isfinite(box.y) || !std::isfinite(box.width) ||
      !std::isfinite(box.height) || box.width < 0.0 || box.height < 0.0) {
    return invalid("invalid detection: non-finite or negative box");
  }
  return circle_in(vision::circle_from_box(box), image);
}

Observation Observation::from_circle(cv::Point2d centre, double radius, cv::Size image) {
  return circle_in(vision::Circle{centre, radius}, image);
}

Observation Observation::from_circle(const vision::Circle& circle, cv::Size image) {
  if (!std::isfinite(circle.elongation) || circle.elongation < 1.0 ||
      !std::isfinite(circle.angle)) {
    return invalid("invalid detection: non-finite elongation or direction, or elongation < 1");
  }
  return circle_in(circle, image);
}

Observation Observation::from_iconic(const cv::Mat& image) {
  if (image.empty()) return invalid("invalid iconic image: empty (0x0)");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) {
    return invalid("invalid iconic image: not CV_8UC1 or CV_8UC3");
  }
  // Checked before the copy: a view of a huge image would otherwise be cloned (and could throw).
  if (image.rows > kMaxIconicSide || image.cols > kMaxIconicSide) {
    return invalid("invalid iconic image: larger than 4096 px, the largest iconic size");
  }
  Observation o;
  o.kind_ = Kind::Iconic;
  o.reason_ = "detection";
  o.iconic_ = image.clone();
  return o;
}

}  // namespace seegrasp::control
