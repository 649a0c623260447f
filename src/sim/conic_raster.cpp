#include "conic_raster.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

namespace seegrasp::sim::detail {

double ImageConic::coverage(double x, double y) const {
  const Eigen::Vector3d p(x, y, f);
  if (front.dot(p) <= 0) return 0.0;
  const Eigen::Vector3d ap = a * p;
  const double q = p.dot(ap);
  const double gx = ap.x(), gy = ap.y();  // half the gradient of Q
  const double g2 = gx * gx + gy * gy;
  // |q / G| >= 0.5 <=> q^2 >= g2: clearly inside or outside, no square root needed.
  if (q * q >= g2) return q > 0 ? 1.0 : 0.0;
  const double g = std::sqrt(g2);
  const double big_g = 2.0 * g;
  const double nx = gx / g, ny = gy / g;
  // n^T Hessian(Q) n, the Hessian being 2 a's upper-left block.
  const double h = 2.0 * (a(0, 0) * nx * nx + 2.0 * a(0, 1) * nx * ny + a(1, 1) * ny * ny);
  // The edge lies where q - G s + h s^2 / 2 = 0: the root nearest the pixel. The first order
  // alone (s = q / G) overestimates |s| on both sides of a convex edge and grows the area by
  // about perimeter / 12 / radius.
  const double disc = big_g * big_g - 2.0 * h * q;
  const double s = disc > 0 ? 2.0 * q / (big_g + std::sqrt(disc)) : q / big_g;
  return 0.5 + s;
}

bool ImageConic::bounded() const {
  return a(0, 0) < 0 && a(0, 0) * a(1, 1) - a(0, 1) * a(0, 1) > 0;
}

bool ImageConic::span(double y, double& x0, double& x1) const {
  const double qa = a(0, 0);
  const double qb = 2.0 * (a(0, 1) * y + a(0, 2) * f);
  const double qc = a(1, 1) * y * y + 2.0 * a(1, 2) * y * f + a(2, 2) * f * f;
  const double disc = qb * qb - 4.0 * qa * qc;
  if (!(qa < 0) || disc <= 0) return false;
  const double r = std::sqrt(disc);
  const double u = (-qb + r) / (2.0 * qa), v = (-qb - r) / (2.0 * qa);
  x0 = std::min(u, v);
  x1 = std::max(u, v);
  return true;
}

bool ImageConic::ellipse(Eigen::Vector2d& centre, double& area, Eigen::Vector2d& half_size) const {
  if (!bounded()) return false;
  const Eigen::Matrix2d s = a.topLeftCorner<2, 2>();
  const Eigen::Vector2d b(a(0, 2) * f, a(1, 2) * f);
  const double c = a(2, 2) * f * f;
  const Eigen::Matrix2d s_inv = s.inverse();
  centre = -s_inv * b;
  const double top = c - b.dot(s_inv * b);  // Q at the centre, its maximum
  if (!(top > 0)) return false;
  // Inside: (x - centre)^T E (x - centre) <= 1 with E = -s / top.
  const Eigen::Matrix2d e = -s / top;
  area = std::numbers::pi / std::sqrt(e.determinant());
  const Eigen::Matrix2d e_inv = e.inverse();
  half_size = Eigen::Vector2d(std::sqrt(e_inv(0, 0)), std::sqrt(e_inv(1, 1)));
  return true;
}

ImageConic ellipsoid_conic(const Eigen::Matrix3d& m, const Eigen::Vector3d& c, double f) {
  // A ray t p meets the ellipsoid where t^2 p'mp - 2 t p'mc + c'mc - 1 = 0: it hits iff the
  // discriminant (p'mc)^2 - (p'mp)(c'mc - 1) = p' [(mc)(mc)' - k m] p >= 0, in front iff p'mc > 0.
  ImageConic conic;
  const Eigen::Vector3d mc = m * c;
  const double k = c.dot(mc) - 1.0;
  conic.a = mc * mc.transpose() - k * m;
  conic.front = mc;
  conic.f = f;
  return conic;
}

void rasterize_conic(const ImageConic& conic, double cx, double cy, int row_lo, int row_hi,
                     int col_lo, int col_hi, cv::Mat& mask) {
  const bool bounded = conic.bounded();
  constexpr double h = 0.5;
  for (int row = row_lo; row <= row_hi; ++row) {
    const double y = row - cy;
    std::uint8_t* out = mask.ptr<std::uint8_t>(row);
    // Pixels whose whole square lies inside are 255 without evaluation. The silhouette is convex,
    // so the square is inside when its four corners are: x - h and x + h inside the spans of the
    // rows y - h and y + h.
    int in_lo = 1, in_hi = 0;
    double a0, a1, b0, b1;
    if (bounded && conic.span(y - h, a0, a1) && conic.span(y + h, b0, b1)) {
      const double x0 = std::max(a0, b0) + h, x1 = std::min(a1, b1) - h;
      if (x0 <= x1) {
        in_lo = std::max(col_lo, static_cast<int>(std::ceil(x0 + cx)));
        in_hi = std::min(col_hi, static_cast<int>(std::floor(x1 + cx)));
      }
    }
    if (in_lo <= in_hi) {
      for (int col = col_lo; col < in_lo; ++col) {
        out[col] = coverage_byte(conic.coverage(col - cx, y));
      }
      std::memset(out + in_lo, 255, static_cast<std::size_t>(in_hi - in_lo + 1));
      for (int col = in_hi + 1; col <= col_hi; ++col) {
        out[col] = coverage_byte(conic.coverage(col - cx, y));
      }
    } else {
      for (int col = col_lo; col <= col_hi; ++col) {
        out[col] = coverage_byte(conic.coverage(col - cx, y));
      }
    }
  }
}

}  // namespace seegrasp::sim::detail
