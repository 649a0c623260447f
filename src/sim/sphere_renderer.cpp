#include "seegrasp/sim/sphere_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>

#include "conic_raster.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

namespace {

void check_ball(const Eigen::Vector3d& c, double radius, const char* where) {
  if (!c.allFinite()) {
    std::ostringstream out;
    out << where << ": ball centre (" << c.transpose() << ") m: expected finite values";
    throw ConfigError(out.str());
  }
  if (!(std::isfinite(radius) && radius > 0)) {
    std::ostringstream out;
    out << where << ": ball radius = " << radius << " m: expected a finite value > 0";
    throw ConfigError(out.str());
  }
}

}  // namespace

SphereProjection project_sphere(const PinholeCamera& camera, const Eigen::Vector3d& c,
                                double radius) {
  check_ball(c, radius, "project_sphere");
  SphereProjection p;
  const double r2 = radius * radius;
  const double k = c.squaredNorm() - r2;
  const int n = camera.resolution();
  if (k <= 0) {
    p.kind = SilhouetteKind::Inside;
    p.in_view = true;
    return p;
  }
  if (c.z() < -radius) {
    p.kind = SilhouetteKind::Behind;
    return p;
  }
  if (c.z() <= radius) {
    p.kind = SilhouetteKind::Unbounded;
    p.in_view = true;  // conservatively: the branch may reach into the image
    return p;
  }
  p.kind = SilhouetteKind::Ellipse;
  const double f = camera.focal_px();
  const cv::Point2d pp = camera.principal_point();
  const double zz = c.z() * c.z() - r2;  // > 0
  p.centre = {pp.x + f * c.x() * c.z() / zz, pp.y + f * c.y() * c.z() / zz};
  p.semi_major = f * radius * std::sqrt(k) / zz;
  p.semi_minor = f * radius / std::sqrt(zz);
  p.angle = (c.x() == 0 && c.y() == 0) ? 0.0 : std::atan2(c.y(), c.x());
  p.area_px = std::numbers::pi * p.semi_major * p.semi_minor;
  p.equal_area_radius = std::sqrt(p.semi_major * p.semi_minor);
  p.centre_projection = {pp.x + f * c.x() / c.z(), pp.y + f * c.y() / c.z()};
  const double ca = std::cos(p.angle), sa = std::sin(p.angle);
  const double hx = std::hypot(p.semi_major * ca, p.semi_minor * sa);
  const double hy = std::hypot(p.semi_major * sa, p.semi_minor * ca);
  p.bounds = cv::Rect2d(p.centre.x - hx, p.centre.y - hy, 2 * hx, 2 * hy);
  const double lo = -0.5, hi = n - 0.5;
  p.in_view = p.bounds.x < hi && p.bounds.x + p.bounds.width > lo && p.bounds.y < hi &&
              p.bounds.y + p.bounds.height > lo;
  p.fully_in_view = p.bounds.x - 0.5 >= lo && p.bounds.x + p.bounds.width + 0.5 <= hi &&
                    p.bounds.y - 0.5 >= lo && p.bounds.y + p.bounds.height + 0.5 <= hi;
  return p;
}

SphereProjection render_sphere_mask(const PinholeCamera& camera, const Eigen::Vector3d& c,
                                    double radius, cv::Mat& mask) {
  const SphereProjection p = project_sphere(camera, c, radius);
  const int n = camera.resolution();
  mask.create(n, n, CV_8UC1);
  const auto fill = [&](int value) {
    for (int row = 0; row < n; ++row) std::memset(mask.ptr(row), value, n);
  };
  if (p.kind == SilhouetteKind::Inside) {
    fill(255);
    return p;
  }
  fill(0);
  if (!p.in_view) return p;

  const cv::Point2d pp = camera.principal_point();
  // The cone of rays that hit the ball: (p.C)^2 - K |p|^2 >= 0 with K = |C|^2 - R^2, the sphere
  // case of detail::ellipsoid_conic scaled by R^4 (the scale changes neither the sign of Q nor
  // the distance estimate).
  detail::ImageConic cone;
  cone.a = c * c.transpose() - (c.squaredNorm() - radius * radius) * Eigen::Matrix3d::Identity();
  cone.front = c;
  cone.f = camera.focal_px();
  int row_lo = 0, row_hi = n - 1, col_lo = 0, col_hi = n - 1;
  if (p.kind == SilhouetteKind::Ellipse) {
    // The bounding box grown by one pixel covers every pixel with non-zero coverage.
    row_lo = std::max(0, static_cast<int>(std::floor(p.bounds.y - 1.0)));
    row_hi = std::min(n - 1, static_cast<int>(std::ceil(p.bounds.y + p.bounds.height + 1.0)));
    col_lo = std::max(0, static_cast<int>(std::floor(p.bounds.x - 1.0)));
    col_hi = std::min(n - 1, static_cast<int>(std::ceil(p.bounds.x + p.bounds.width + 1.0)));
  }
  detail::rasterize_conic(cone, pp.x, pp.y, row_lo, row_hi, col_lo, col_hi, mask);
  return p;
}

}  // namespace seegrasp::sim
