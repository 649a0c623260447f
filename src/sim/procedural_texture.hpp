#pragma once
// The colour camera's procedural textures: value noise (the bodies' mottling) and the table's
// tileable pattern. Private to seegrasp::sim.
#include <cstdint>
#include <opencv2/core.hpp>

#include "seegrasp/sim/color_camera.hpp"

namespace seegrasp::sim::detail {

// Value noise in [0, 1); `period` > 0 wraps the lattice in x and y (tileable textures).
double value_noise(double x, double y, double z, std::uint64_t seed, std::int64_t period = 0);

// The table's pattern as a tileable texture of relative albedo changes in [-1, 1]: kTexels
// texels per side, kUnits pattern cells per side.
inline constexpr int kTexels = 256;
inline constexpr int kUnits = 16;

// That texture for `pattern` (CV_32F; all 0 for Plain).
cv::Mat make_pattern(TableLook::Pattern pattern, std::uint64_t seed);

// The texture at (u, v) in texels: bilinear with wrap-around.
double sample_pattern(const cv::Mat& tex, double u, double v);

}  // namespace seegrasp::sim::detail
