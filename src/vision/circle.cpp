#include "seegrasp/vision/circle.hpp"

#include <cmath>
#include <cstdint>
#include <numbers>
#include <sstream>

#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {

namespace {

// Sums of weight, weight * column, weight * row and the second-order products over the mask, in
// integers so the result does not depend on the summation order (bit-identical runs) and loses
// nothing (255 * 4095^2 * 4096^2 < 2^64 for the widest mask IconicConfig allows).
struct MaskMoments {
  std::uint64_t m00 = 0, m10 = 0, m01 = 0, m20 = 0, m11 = 0, m02 = 0;
};

template <bool kBinary>
MaskMoments moments_of(const cv::Mat& mask) {
  MaskMoments m;
  for (int row = 0; row < mask.rows; ++row) {
    const std::uint8_t* p = mask.ptr<std::uint8_t>(row);
    // 32-bit row sums vectorise well and cannot overflow: 255 * 4095 * 4096 < 2^32 for the widest
    // mask IconicConfig allows; wider masks take the 64-bit path.
    if (mask.cols <= 4096) {
      std::uint32_t s0 = 0, s1 = 0;
      std::uint64_t s2 = 0;
      for (int col = 0; col < mask.cols; ++col) {
        const std::uint32_t w = kBinary ? (p[col] != 0 ? 255u : 0u) : p[col];
        s0 += w;
        s1 += w * static_cast<std::uint32_t>(col);
        s2 += std::uint64_t{w * static_cast<std::uint32_t>(col)} * static_cast<std::uint32_t>(col);
      }
      const auto r = static_cast<std::uint64_t>(row);
      m.m00 += s0;
      m.m10 += s1;
      m.m01 += std::uint64_t{s0} * r;
      m.m20 += s2;
      m.m11 += std::uint64_t{s1} * r;
      m.m02 += std::uint64_t{s0} * r * r;
    } else {
      // Wider masks may wrap the second-order sums; the centroid and area stay exact.
      std::uint64_t s0 = 0, s1 = 0, s2 = 0;
      for (int col = 0; col < mask.cols; ++col) {
        const std::uint64_t w = kBinary ? (p[col] != 0 ? 255u : 0u) : p[col];
        s0 += w;
        s1 += w * static_cast<std::uint64_t>(col);
        s2 += w * static_cast<std::uint64_t>(col) * static_cast<std::uint64_t>(col);
      }
      const auto r = static_cast<std::uint64_t>(row);
      m.m00 += s0;
      m.m10 += s1;
      m.m01 += s0 * r;
      m.m20 += s2;
      m.m11 += s1 * r;
      m.m02 += s0 * r * r;
    }
  }
  return m;
}

}  // namespace

std::optional<Circle> circle_from_mask(const cv::Mat& mask, MaskEncoding encoding) {
  if (mask.empty() || mask.type() != CV_8UC1) {
    std::ostringstream out;
    out << "circle_from_mask: mask has type " << cv::typeToString(mask.type()) << " and size "
        << mask.cols << "x" << mask.rows << ", expected a non-empty CV_8UC1 mask";
    throw ConfigError(out.str());
  }
  const MaskMoments m =
      encoding == MaskEncoding::Binary ? moments_of<true>(mask) : moments_of<false>(mask);
  if (m.m00 == 0) return std::nullopt;
  const double w = static_cast<double>(m.m00);
  Circle c;
  c.centre = {static_cast<double>(m.m10) / w, static_cast<double>(m.m01) / w};
  const double area_px = w / 255.0;
  c.radius = std::sqrt(area_px / std::numbers::pi);
  if (mask.cols <= 4096 && mask.rows <= 4096) {
    // Central moments per unit weight: the silhouette's covariance.
    const double xx = static_cast<double>(m.m20) / w - c.centre.x * c.centre.x;
    const double xy = static_cast<double>(m.m11) / w - c.centre.x * c.centre.y;
    const double yy = static_cast<double>(m.m02) / w - c.centre.y * c.centre.y;
    const double half_trace = 0.5 * (xx + yy);
    const double spread = std::hypot(0.5 * (xx - yy), xy);
    const double major = half_trace + spread, minor = half_trace - spread;
    if (major > 0.0 && spread > 1e-12 * major) {
      c.elongation = minor > major / (kMaxElongation * kMaxElongation)
                         ? std::sqrt(major / minor)
                         : kMaxElongation;
      c.angle = 0.5 * std::atan2(2.0 * xy, xx - yy);
      if (c.angle <= -0.5 * std::numbers::pi) c.angle += std::numbers::pi;
    }
  }
  return c;
}

Circle circle_from_box(const cv::Rect2d& box) {
  if (!(std::isfinite(box.x) && std::isfinite(box.y) && std::isfinite(box.width) &&
        std::isfinite(box.height) && box.width >= 0 && box.height >= 0)) {
    std::ostringstream out;
    out << "circle_from_box: box = [x " << box.x << ", y " << box.y << ", width " << box.width
        << ", height " << box.height << "]: expected finite values with width, height >= 0";
    throw ConfigError(out.str());
  }
  Circle c;
  c.centre = {box.x + 0.5 * box.width, box.y + 0.5 * box.height};
  c.radius = 0.5 * std::sqrt(box.width * box.height);
  return c;
}

}  // namespace seegrasp::vision
