#include "seegrasp/sim/sphere_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>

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

// The cone's quadratic in image-plane coordinates (x, y) = pixel - principal point, the ray being
// p = (x, y, f): Q = (p.C)^2 - K |p|^2 with K = |C|^2 - R^2. A pixel centre is inside the
// silhouette iff Q >= 0 and p.C > 0 (the forward nappe).
struct Cone {
  double X, Y, Z, K, f;

  // Coverage in [0, 1] of the pixel whose centre is at (x, y): 0.5 + s, s the signed distance
  // (px, positive inside) to the edge along the gradient of Q, from Q's second-order expansion
  // q - G s + h s^2 / 2 = 0 (G = |grad Q|, h = the curvature of Q along the gradient). The first
  // order alone (s = q / G) overestimates |s| on both sides of a convex edge and grows the area
  // by ~ perimeter / 12 / radius.
  double coverage(double x, double y) const {
    const double l = x * X + y * Y + f * Z;
    if (l <= 0) return 0.0;
    const double q = l * l - K * (x * x + y * y + f * f);
    const double gx = l * X - K * x, gy = l * Y - K * y;  // half the gradient of Q
    const double g2 = gx * gx + gy * gy;
    // |q / G| >= 0.5 <=> q^2 >= g2: clearly inside or outside, no square root needed.
    if (q * q >= g2) return q > 0 ? 1.0 : 0.0;
    const double g = std::sqrt(g2);
    const double big_g = 2.0 * g;
    const double along = (X * gx + Y * gy) / g;  // (X, Y) . unit gradient
    const double h = 2.0 * (along * along - K);  // n^T Hessian(Q) n
    const double disc = big_g * big_g - 2.0 * h * q;
    const double s = disc > 0 ? 2.0 * q / (big_g + std::sqrt(disc)) : q / big_g;
    return 0.5 + s;
  }

  // The interval [x0, x1] of the row at height y where Q >= 0 (for A = X^2 - K < 0, the bounded
  // case); false if the row misses the silhouette.
  bool span(double y, double& x0, double& x1) const {
    const double a = X * X - K;
    const double m = y * Y + f * Z;
    const double b = 2.0 * X * m;
    const double c = m * m - K * (y * y + f * f);
    const double disc = b * b - 4.0 * a * c;
    if (!(a < 0) || disc <= 0) return false;
    const double r = std::sqrt(disc);
    const double u = (-b + r) / (2.0 * a), v = (-b - r) / (2.0 * a);
    x0 = std::min(u, v);
    x1 = std::max(u, v);
    return true;
  }
};

inline std::uint8_t to_byte(double coverage) {
  return static_cast<std::uint8_t>(std::clamp(coverage, 0.0, 1.0) * 255.0 + 0.5);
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
  const Cone cone{c.x(), c.y(), c.z(), c.squaredNorm() - radius * radius, camera.focal_px()};
  int row_lo = 0, row_hi = n - 1, col_lo = 0, col_hi = n - 1;
  if (p.kind == SilhouetteKind::Ellipse) {
    // The bounding box grown by one pixel covers every pixel with non-zero coverage.
    row_lo = std::max(0, static_cast<int>(std::floor(p.bounds.y - 1.0)));
    row_hi = std::min(n - 1, static_cast<int>(std::ceil(p.bounds.y + p.bounds.height + 1.0)));
    col_lo = std::max(0, static_cast<int>(std::floor(p.bounds.x - 1.0)));
    col_hi = std::min(n - 1, static_cast<int>(std::ceil(p.bounds.x + p.bounds.width + 1.0)));
  }
  constexpr double h = 0.5;
  for (int row = row_lo; row <= row_hi; ++row) {
    const double y = row - pp.y;
    std::uint8_t* out = mask.ptr<std::uint8_t>(row);
    // Pixels whose whole square lies inside are 255 without evaluation. The silhouette is convex,
    // so the square is inside when its four corners are: x - h and x + h inside the spans of the
    // rows y - h and y + h.
    int in_lo = 1, in_hi = 0;
    double a0, a1, b0, b1;
    if (p.kind == SilhouetteKind::Ellipse && cone.span(y - h, a0, a1) && cone.span(y + h, b0, b1)) {
      const double x0 = std::max(a0, b0) + h, x1 = std::min(a1, b1) - h;
      if (x0 <= x1) {
        in_lo = std::max(col_lo, static_cast<int>(std::ceil(x0 + pp.x)));
        in_hi = std::min(col_hi, static_cast<int>(std::floor(x1 + pp.x)));
      }
    }
    if (in_lo <= in_hi) {
      for (int col = col_lo; col < in_lo; ++col) out[col] = to_byte(cone.coverage(col - pp.x, y));
      std::memset(out + in_lo, 255, static_cast<std::size_t>(in_hi - in_lo + 1));
      for (int col = in_hi + 1; col <= col_hi; ++col) {
        out[col] = to_byte(cone.coverage(col - pp.x, y));
      }
    } else {
      for (int col = col_lo; col <= col_hi; ++col) {
        out[col] = to_byte(cone.coverage(col - pp.x, y));
      }
    }
  }
  return p;
}

}  // namespace seegrasp::sim
