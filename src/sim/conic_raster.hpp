#pragma once
// Anti-aliased rasterisation of the silhouette of a quadric seen from the camera's centre (a
// sphere, an ellipsoid, a flat disc): the set of rays that hit the body is a cone, and its cut
// with the image plane is the conic Q(x, y) = p^T A p >= 0, p = (x, y, f), (x, y) = pixel -
// principal point. Only rays with front . p > 0 count (the nappe in front of the camera).
//
// A pixel's value is 255 * clamp(0.5 + s, 0, 1), s the signed distance (px, positive inside) of its
// centre to the edge along the gradient of Q, from Q's second-order expansion (the same ramp as
// vision::draw_disc). Pixels whose whole square lies inside a bounded conic are set without
// evaluation. Private to seegrasp::sim.
#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

namespace seegrasp::sim::detail {

struct ImageConic {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();  // the cone's quadratic form (symmetric)
  Eigen::Vector3d front = Eigen::Vector3d::UnitZ();  // rays with front . p > 0 are in front
  double f = 1.0;                                    // focal length, px

  // Coverage in [0, 1] of the pixel centred at (x, y) (principal point at 0).
  double coverage(double x, double y) const;
  // True if the conic is a bounded ellipse (the 2x2 part negative definite).
  bool bounded() const;
  // For a bounded conic: the interval [x0, x1] of row y inside the silhouette; false if the row
  // misses it.
  bool span(double y, double& x0, double& x1) const;
  // For a bounded conic: centre (principal point at 0), the area and the axis-aligned half sizes.
  bool ellipse(Eigen::Vector2d& centre, double& area, Eigen::Vector2d& half_size) const;
};

// The cone of rays that hit the solid ellipsoid {X : (X - c)^T m (X - c) <= 1} (camera frame; m
// symmetric positive definite), for a camera outside it (c^T m c > 1).
ImageConic ellipsoid_conic(const Eigen::Matrix3d& m, const Eigen::Vector3d& c, double f);

// Rasterises `conic` into `mask` (n x n CV_8UC1, already cleared) over rows and columns
// [lo, hi] (the caller's bounding box, clamped to the image); principal point (cx, cy).
void rasterize_conic(const ImageConic& conic, double cx, double cy, int row_lo, int row_hi,
                     int col_lo, int col_hi, cv::Mat& mask);

inline std::uint8_t coverage_byte(double coverage) {
  return static_cast<std::uint8_t>((coverage <= 0 ? 0.0 : coverage >= 1 ? 1.0 : coverage) * 255.0 +
                                   0.5);
}

}  // namespace seegrasp::sim::detail
