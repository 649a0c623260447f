// Matrix-vector products, int8 quantisation, dropout masks and the loss.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "kernel_table.hpp"
#include "layers.hpp"

namespace seegrasp::nn::layers {

void gemv(int rows, int cols, const float* w, std::ptrdiff_t ldw, const float* x, float* y,
          bool accumulate) {
  detail::active_kernels().gemv_f32(rows, cols, w, ldw, x, y, accumulate);
}

void gemv_bf16(int rows, int cols, const std::uint16_t* w, std::ptrdiff_t ldw, const float* x,
               float* y, bool accumulate) {
  detail::active_kernels().gemv_bf16(rows, cols, w, ldw, x, y, accumulate);
}

void gemv_int8(int rows, int cols, const std::int8_t* w, std::ptrdiff_t ldw, const float* scale,
               const float* x, float* y, bool accumulate) {
  detail::active_kernels().gemv_s8(rows, cols, w, ldw, scale, x, y, accumulate);
}

void quantize_rows_int8(int rows, int cols, const float* w, std::ptrdiff_t ldw, std::int8_t* q,
                        float* scale) {
  for (int r = 0; r < rows; ++r) {
    const float* row = w + ldw * r;
    float largest = 0.0f;
    for (int j = 0; j < cols; ++j) largest = std::max(largest, std::abs(row[j]));
    const float s = largest > 0.0f ? largest / 127.0f : 1.0f;
    scale[r] = s;
    std::int8_t* out = q + std::ptrdiff_t(cols) * r;
    for (int j = 0; j < cols; ++j) {
      const float v = std::round(row[j] / s);
      out[j] = static_cast<std::int8_t>(std::clamp(v, -127.0f, 127.0f));
    }
  }
}

void dropout_mask(float p, Rng& rng, std::span<float> mask) {
  if (p <= 0.0f) {
    for (auto& m : mask) m = 1.0f;
    return;
  }
  const float keep = 1.0f / (1.0f - p);
  for (auto& m : mask) m = rng.uniform() < p ? 0.0f : keep;
}

double mse_loss(std::span<const float> y, std::span<const float> t, std::span<float> dy) {
  const std::size_t n = y.size();
  if (n == 0) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = double(y[i]) - double(t[i]);
    sum += d * d;
  }
  if (!dy.empty()) {
    const double scale = 2.0 / double(n);
    for (std::size_t i = 0; i < n; ++i) {
      dy[i] = static_cast<float>(scale * (double(y[i]) - double(t[i])));
    }
  }
  return sum / double(n);
}

}  // namespace seegrasp::nn::layers
