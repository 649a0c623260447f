#include "seegrasp/vision/circle.hpp"

#include <cmath>
#include <cstdint>
#include <numbers>
#include <sstream>

#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {

namespace {

// Sums of weight, weight * column and weight * row over the mask, in integers so the result does
// not depend on the summation order (bit-identical runs) and loses nothing.
struct MaskMoments {
  std::uint64_t m00 = 0, m10 = 0, m01 = 0;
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
      for (int col = 0; col < mask.cols; ++col) {
        const std::uint32_t w = kBinary ? (p[col] != 0 ? 255u : 0u) : p[col];
        s0 += w;
        s1 += w * static_cast<std::uint32_t>(col);
      }
      m.m00 += s0;
      m.m10 += s1;
      m.m01 += static_cast<std::uint64_t>(s0) * static_cast<std::uint64_t>(row);
    } else {
      std::uint64_t s0 = 0, s1 = 0;
      for (int col = 0; col < mask.cols; ++col) {
        const std::uint64_t w = kBinary ? (p[col] != 0 ? 255u : 0u) : p[col];
        s0 += w;
        s1 += w * static_cast<std::uint64_t>(col);
      }
      m.m00 += s0;
      m.m10 += s1;
      m.m01 += s0 * static_cast<std::uint64_t>(row);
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
