// Procedural textures: hashes of the lattice point, not a random stream, since a texture is a
// function of place (the same point looks the same in every frame).
#include "procedural_texture.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace seegrasp::sim::detail {

namespace {

std::uint64_t hash3(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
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

double lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  return static_cast<double>(hash3(x, y, z, seed) >> 11) * 0x1.0p-53;  // [0, 1)
}

double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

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

double value_noise(double x, double y, double z, std::uint64_t seed, std::int64_t period) {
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

double sample_pattern(const cv::Mat& tex, double u, double v) {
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
