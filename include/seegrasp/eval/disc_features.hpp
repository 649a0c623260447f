#pragma once
// IBVS's image features of the disc in an iconic image (ibvs_policy.hpp), for every baseline that
// decides on the image: s = (x, y, rho), the disc's coverage-weighted centroid and equal-area
// radius (vision::circle_from_mask) in normalised coordinates of a pinhole with the camera's FOV
// at the iconic size (x = (u - c) / f, y = (v - c) / f, rho = r / f), and the error s - s*
// against the target disc s* = (0, 0, rho*). Needs the camera's FOV (intrinsics), which the
// learned policy does not.
//
// Threading: const methods are reentrant; features() allocates nothing.
#include <Eigen/Core>
#include <optional>
#include <opencv2/core.hpp>

#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::eval {

class DiscFeatures {
 public:
  // `size`: the iconic image's side (px, >= 1); `fov_deg` in (0, 180). Throws ConfigError.
  DiscFeatures(int size, double fov_deg, const vision::TargetImageConfig& target);

  // s of the disc in `current` (CV_8UC1 coverage at the iconic size); nullopt without a disc.
  std::optional<Eigen::Vector3d> features(const cv::Mat& current) const;
  // s - s*.
  Eigen::Vector3d error(const Eigen::Vector3d& s) const {
    return {s.x(), s.y(), s.z() - desired_rho_};
  }
  double desired_rho() const { return desired_rho_; }

 private:
  double focal_px_;     // px, at the iconic size
  double centre_px_;    // px, principal point (both axes)
  double desired_rho_;  // normalised target radius
};

}  // namespace seegrasp::eval
