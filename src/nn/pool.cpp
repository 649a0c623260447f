#include <cmath>
#include <cstring>

#include "kernel_table.hpp"
#include "layers.hpp"

namespace seegrasp::nn::layers {

void maxpool_forward(const PoolShape& s, const float* x, float* y, std::int32_t* argmax,
                     int c_begin, int c_end) {
  detail::active_kernels().maxpool_chw(s, x, y, argmax, c_begin, c_end < 0 ? s.channels : c_end);
}

void maxpool_backward(const PoolShape& s, const float* dy, const std::int32_t* argmax, float* dx) {
  std::memset(dx, 0, sizeof(float) * s.input_size());
  const std::size_t in_plane = std::size_t(s.in_height) * s.in_width;
  const std::size_t out_plane = std::size_t(s.out_height()) * s.out_width();
  for (int c = 0; c < s.channels; ++c) {
    float* plane = dx + in_plane * c;
    const float* g = dy + out_plane * c;
    const std::int32_t* arg = argmax + out_plane * c;
    for (std::size_t i = 0; i < out_plane; ++i) plane[arg[i]] += g[i];
  }
}

void adaptive_avgpool_forward(const AdaptivePoolShape& s, const float* x, float* y, int c_begin,
                              int c_end) {
  if (c_end < 0) c_end = s.channels;
  const std::size_t in_plane = std::size_t(s.in_height) * s.in_width;
  const std::size_t out_plane = std::size_t(s.out_height) * s.out_width;
  for (int c = c_begin; c < c_end; ++c) {
    const float* plane = x + in_plane * c;
    float* out = y + out_plane * c;
    for (int oy = 0; oy < s.out_height; ++oy) {
      const int y0 = adaptive_bin_begin(oy, s.in_height, s.out_height);
      const int y1 = adaptive_bin_end(oy, s.in_height, s.out_height);
      for (int ox = 0; ox < s.out_width; ++ox) {
        const int x0 = adaptive_bin_begin(ox, s.in_width, s.out_width);
        const int x1 = adaptive_bin_end(ox, s.in_width, s.out_width);
        float sum = 0.0f;
        for (int iy = y0; iy < y1; ++iy) {
          for (int ix = x0; ix < x1; ++ix) sum += plane[iy * s.in_width + ix];
        }
        out[oy * s.out_width + ox] = sum / static_cast<float>((y1 - y0) * (x1 - x0));
      }
    }
  }
}

void adaptive_avgpool_backward(const AdaptivePoolShape& s, const float* dy, float* dx) {
  std::memset(dx, 0, sizeof(float) * s.input_size());
  const std::size_t in_plane = std::size_t(s.in_height) * s.in_width;
  const std::size_t out_plane = std::size_t(s.out_height) * s.out_width;
  for (int c = 0; c < s.channels; ++c) {
    float* plane = dx + in_plane * c;
    const float* g = dy + out_plane * c;
    for (int oy = 0; oy < s.out_height; ++oy) {
      const int y0 = adaptive_bin_begin(oy, s.in_height, s.out_height);
      const int y1 = adaptive_bin_end(oy, s.in_height, s.out_height);
      for (int ox = 0; ox < s.out_width; ++ox) {
        const int x0 = adaptive_bin_begin(ox, s.in_width, s.out_width);
        const int x1 = adaptive_bin_end(ox, s.in_width, s.out_width);
        const float share = g[oy * s.out_width + ox] / static_cast<float>((y1 - y0) * (x1 - x0));
        for (int iy = y0; iy < y1; ++iy) {
          for (int ix = x0; ix < x1; ++ix) plane[iy * s.in_width + ix] += share;
        }
      }
    }
  }
}

}  // namespace seegrasp::nn::layers
