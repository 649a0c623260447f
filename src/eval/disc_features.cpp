#include "seegrasp/eval/disc_features.hpp"

#include <cmath>
#include <numbers>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/vision/circle.hpp"

namespace seegrasp::eval {

DiscFeatures::DiscFeatures(int size, double fov_deg, const vision::TargetImageConfig& target) {
  target.validate();
  if (size < 1) check::fail("DiscFeatures", "size", size, "an image side >= 1 px");
  if (!(std::isfinite(fov_deg) && fov_deg > 0 && fov_deg < 180)) {
    check::fail("DiscFeatures", "fov_deg", fov_deg, "degrees in (0, 180)");
  }
  const double side = size;
  // The intrinsics at the iconic size: the camera image is square and only scaled to it.
  focal_px_ = 0.5 * side / std::tan(0.5 * fov_deg * std::numbers::pi / 180.0);
  centre_px_ = 0.5 * (side - 1.0);
  desired_rho_ = target.radius_fraction * side / focal_px_;
}

std::optional<Eigen::Vector3d> DiscFeatures::features(const cv::Mat& current) const {
  const std::optional<vision::Circle> circle =
      vision::circle_from_mask(current, vision::MaskEncoding::Coverage);
  if (!circle || !(circle->radius > 0)) return std::nullopt;
  return Eigen::Vector3d((circle->centre.x - centre_px_) / focal_px_,
                         (circle->centre.y - centre_px_) / focal_px_, circle->radius / focal_px_);
}

}  // namespace seegrasp::eval
