#pragma once
// The colour camera's procedural textures: value noise (the bodies' mottling) and the table's
// tileable pattern. Hashes of the lattice point, not a random stream: a texture is a function of
// place, the same in every frame. Private to seegrasp::sim.
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>

#include "seegrasp/sim/color_camera.hpp"

namespace seegrasp::sim::detail {

// Inline: the renderer samples the noise and the pattern per ray, and the mottling's calls
// (period 0) fold the wrap away.

inline std::uint64_t hash3(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  // One multiply-xorshift mix of the three coordinates (a texture needs decorrelated lattice
  // values, not a random stream).
  std::uint64_t h = seed ^ (static_cast<std::uint64_t>(x) * 0x9e3779b97f4a7c15ULL) ^
                    (static_cast<std::uint64_t>(y) * 0xc2b2ae3d27d4eb4fULL) ^
                    (static_cast<std::uint64_t>(z) * 0x165667b19e3779f9ULL);
  h ^= h >> 31;
  h *= 0xbf58476d1ce4e5b9ULL;
  h ^= h >> 29;
  h *= 0x94d049bb133111ebULL;
  h ^= h >> 32;
  return h;
}

inline double lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  return static_cast<double>(hash3(x, y, z, seed) >> 11) * 0x1.0p-53;  // [0, 1)
}

inline double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

// Value noise in [0, 1); `period` > 0 wraps the lattice in x and y (tileable textures).
inline double value_noise(double x, double y, double z, std::uint64_t seed,
                          std::int64_t period = 0) {
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const auto iz = static_cast<std::int64_t>(fz);
  const double tx = smooth(x - fx), ty = smooth(y - fy), tz = smooth(z - fz);
  const auto wrap = [&](std::int64_t v) {
    return period > 0 ? ((v % period) + period) % period : v;
  };
  double c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d) c[a][b][d] = lattice(wrap(ix + a), wrap(iy + b), iz + d, seed);
  const auto lerp = [](double p, double q, double t) { return p + (q - p) * t; };
  const double x00 = lerp(c[0][0][0], c[1][0][0], tx), x10 = lerp(c[0][1][0], c[1][1][0], tx);
  const double x01 = lerp(c[0][0][1], c[1][0][1], tx), x11 = lerp(c[0][1][1], c[1][1][1], tx);
  return lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz);
}

// The table's pattern as a tileable texture of relative albedo changes in [-1, 1]: kTexels
// texels per side, kUnits pattern cells per side.
inline constexpr int kTexels = 256;
inline constexpr int kUnits = 16;

// That texture for `pattern` (CV_32F; all 0 for Plain).
cv::Mat make_pattern(TableLook::Pattern pattern, std::uint64_t seed);

// The texture at (u, v) in texels: bilinear with wrap-around.
inline double sample_pattern(const cv::Mat& tex, double u, double v) {
  const double fu = std::floor(u), fv = std::floor(v);
  const int i0 = static_cast<int>(static_cast<std::int64_t>(fu) & (kTexels - 1));
  const int j0 = static_cast<int>(static_cast<std::int64_t>(fv) & (kTexels - 1));
  const int i1 = (i0 + 1) & (kTexels - 1), j1 = (j0 + 1) & (kTexels - 1);
  const double a = u - fu, b = v - fv;
  const float* r0 = tex.ptr<float>(j0);
  const float* r1 = tex.ptr<float>(j1);
  return (1 - b) * ((1 - a) * r0[i0] + a * r0[i1]) + b * ((1 - a) * r1[i0] + a * r1[i1]);
}

}  // namespace seegrasp::sim::detail
