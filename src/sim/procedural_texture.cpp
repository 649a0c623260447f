// The table's tileable pattern, made once per pattern and seed (the renderer keeps it).
#include "procedural_texture.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace seegrasp::sim::detail {

namespace {

// Three octaves, in [-1, 1].
double fbm(double x, double y, std::uint64_t seed, std::int64_t period) {
  double sum = 0, norm = 0, amp = 1;
  for (int o = 0; o < 3; ++o) {
    sum += amp * (2.0 * value_noise(x, y, 0.0, seed + o, period) - 1.0);
    norm += amp;
    x *= 2, y *= 2, period *= 2, amp *= 0.5;
  }
  return sum / norm;
}

}  // namespace

cv::Mat make_pattern(TableLook::Pattern pattern, std::uint64_t seed) {
  cv::Mat tex(kTexels, kTexels, CV_32F, cv::Scalar(0));
  if (pattern == TableLook::Pattern::Plain) return tex;
  for (int j = 0; j < kTexels; ++j) {
    float* row = tex.ptr<float>(j);
    for (int i = 0; i < kTexels; ++i) {
      const double x = static_cast<double>(i) * kUnits / kTexels;
      const double y = static_cast<double>(j) * kUnits / kTexels;
      double v = 0;
      switch (pattern) {
        case TableLook::Pattern::Plain:
          break;
        case TableLook::Pattern::Noise:
          v = fbm(x, y, seed, kUnits);
          break;
        case TableLook::Pattern::Grain: {
          // Stripes along y, their phase bent by slow noise, plus fine fibres.
          const double bend = 1.2 * fbm(0.25 * x, 0.125 * y, seed, kUnits / 4);
          v = 0.75 * std::sin(2.0 * std::numbers::pi * (x + bend)) +
              0.25 * fbm(2.0 * x, 0.25 * y, seed + 7, kUnits * 2 / 4);
          break;
        }
        case TableLook::Pattern::Checker: {
          const int parity =
              (static_cast<int>(std::floor(x)) + static_cast<int>(std::floor(y))) & 1;
          v = (parity ? 0.85 : -0.85) + 0.15 * fbm(x, y, seed, kUnits);
          break;
        }
      }
      row[i] = static_cast<float>(std::clamp(v, -1.0, 1.0));
    }
  }
  return tex;
}

}  // namespace seegrasp::sim::detail
