#include "seegrasp/sim/camera.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;

void check_fov(std::string_view where, double fov_deg) {
  if (!(std::isfinite(fov_deg) && fov_deg > 0 && fov_deg < 180)) {
    check::fail(where, "fov_deg", fov_deg, "degrees in (0, 180), e.g. 70");
  }
}
}  // namespace

void CameraConfig::validate() const {
  check_fov("CameraConfig", fov_deg);
  if (resolution < 8 || resolution > 4096) {
    check::fail("CameraConfig", "resolution", resolution, "an integer in [8, 4096] px");
  }
}

PinholeCamera::PinholeCamera(const CameraConfig& config) : config_(config) {
  config_.validate();
  focal_px_ = 0.5 * config_.resolution / std::tan(0.5 * fov_rad());
}

double PinholeCamera::fov_rad() const { return config_.fov_deg * kDegToRad; }

cv::Point2d PinholeCamera::principal_point() const {
  const double c = 0.5 * (config_.resolution - 1);
  return {c, c};
}

std::optional<cv::Point2d> PinholeCamera::project(const Eigen::Vector3d& p) const {
  if (!p.allFinite() || p.z() <= 0) return std::nullopt;
  const cv::Point2d c = principal_point();
  return cv::Point2d(c.x + focal_px_ * p.x() / p.z(), c.y + focal_px_ * p.y() / p.z());
}

Eigen::Vector3d PinholeCamera::ray(cv::Point2d pixel) const {
  const cv::Point2d c = principal_point();
  return Eigen::Vector3d(pixel.x - c.x, pixel.y - c.y, focal_px_).normalized();
}

double grasp_distance(double ball_radius, double fov_deg, const vision::TargetImageConfig& target) {
  check::positive("grasp_distance", "ball_radius", ball_radius);
  check_fov("grasp_distance", fov_deg);
  target.validate();
  // On-axis silhouette radius / half image side = tan(asin(R/D)) / tan(fov/2), and the target's
  // radius / half side = 2 * radius_fraction.
  const double t = 2.0 * target.radius_fraction * std::tan(0.5 * fov_deg * kDegToRad);
  return ball_radius * std::sqrt(1.0 + t * t) / t;
}

double on_axis_silhouette_radius(const PinholeCamera& camera, double ball_radius, double distance) {
  check::positive("on_axis_silhouette_radius", "ball_radius", ball_radius);
  if (!(std::isfinite(distance) && distance > ball_radius)) {
    check::fail("on_axis_silhouette_radius", "distance", distance,
                "a finite distance (m) greater than the ball radius");
  }
  return camera.focal_px() * std::tan(std::asin(ball_radius / distance));
}

Eigen::Matrix3d camera_rotation_looking_along(const Eigen::Vector3d& optical_axis,
                                              const Eigen::Vector3d& image_down_hint) {
  if (!optical_axis.allFinite() || optical_axis.norm() < 1e-12) {
    throw ConfigError("camera_rotation_looking_along: optical_axis must be non-zero and finite");
  }
  if (!image_down_hint.allFinite() || image_down_hint.norm() < 1e-12) {
    throw ConfigError("camera_rotation_looking_along: image_down_hint must be non-zero and finite");
  }
  const Eigen::Vector3d z = optical_axis.normalized();
  Eigen::Vector3d y = image_down_hint - image_down_hint.dot(z) * z;  // Gram-Schmidt
  if (y.norm() < 1e-9 * image_down_hint.norm()) {
    throw ConfigError(
        "camera_rotation_looking_along: image_down_hint is parallel to the optical axis");
  }
  y.normalize();
  Eigen::Matrix3d r;
  r.col(0) = y.cross(z);  // x = y x z for a right-handed (x right, y down, z forward) frame
  r.col(1) = y;
  r.col(2) = z;
  return r;
}

Eigen::Isometry3d camera_pose_looking_along(const Eigen::Vector3d& position,
                                            const Eigen::Vector3d& optical_axis,
                                            const Eigen::Vector3d& image_down_hint) {
  if (!position.allFinite()) throw ConfigError("camera_pose_looking_along: position not finite");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = camera_rotation_looking_along(optical_axis, image_down_hint);
  pose.translation() = position;
  return pose;
}

}  // namespace seegrasp::sim
