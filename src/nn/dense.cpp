// Fully connected kernels, element-wise layers and the loss.
#include <cmath>
#include <cstring>

#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VL__)
#define SEEGRASP_AVX512 1
#include <immintrin.h>
#else
#define SEEGRASP_AVX512 0
#endif

#include "seegrasp/nn/layers.hpp"

namespace seegrasp::nn::layers {

std::uint16_t to_bf16(float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  if ((bits & 0x7f800000u) == 0x7f800000u && (bits & 0x007fffffu) != 0) {
    return static_cast<std::uint16_t>((bits >> 16) | 0x0040u);  // keep NaN a (quiet) NaN
  }
  const std::uint32_t rounding = 0x7fffu + ((bits >> 16) & 1u);
  return static_cast<std::uint16_t>((bits + rounding) >> 16);
}

float from_bf16(std::uint16_t bits) {
  const std::uint32_t wide = std::uint32_t{bits} << 16;
  float value;
  std::memcpy(&value, &wide, sizeof value);
  return value;
}

namespace {

#if SEEGRASP_AVX512
// Four rows share each load of x; four independent accumulators hide the FMA latency. The head
// is memory-bound at batch 1, so this only has to keep the loads streaming.
inline __m512 load_weights(const float* p) { return _mm512_loadu_ps(p); }
inline __m512 load_weights_masked(const float* p, __mmask16 m) {
  return _mm512_maskz_loadu_ps(m, p);
}
inline __m512 load_weights(const std::uint16_t* p) {
  const __m256i raw = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  return _mm512_castsi512_ps(_mm512_slli_epi32(_mm512_cvtepu16_epi32(raw), 16));
}
inline __m512 load_weights_masked(const std::uint16_t* p, __mmask16 m) {
  const __m256i raw = _mm256_maskz_loadu_epi16(m, p);
  return _mm512_castsi512_ps(_mm512_slli_epi32(_mm512_cvtepu16_epi32(raw), 16));
}

template <typename W>
void gemv_avx512(int rows, int cols, const W* w, std::ptrdiff_t ldw, const float* x, float* y,
                 bool accumulate) {
  const int full = cols / 16 * 16;
  const __mmask16 tail = static_cast<__mmask16>((1u << (cols - full)) - 1u);
  int r = 0;
  for (; r + 4 <= rows; r += 4) {
    const W* w0 = w + ldw * r;
    const W* w1 = w0 + ldw;
    const W* w2 = w1 + ldw;
    const W* w3 = w2 + ldw;
    __m512 a0 = _mm512_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
    for (int j = 0; j < full; j += 16) {
      const __m512 xv = _mm512_loadu_ps(x + j);
      a0 = _mm512_fmadd_ps(load_weights(w0 + j), xv, a0);
      a1 = _mm512_fmadd_ps(load_weights(w1 + j), xv, a1);
      a2 = _mm512_fmadd_ps(load_weights(w2 + j), xv, a2);
      a3 = _mm512_fmadd_ps(load_weights(w3 + j), xv, a3);
    }
    if (tail) {
      const __m512 xv = _mm512_maskz_loadu_ps(tail, x + full);
      a0 = _mm512_fmadd_ps(load_weights_masked(w0 + full, tail), xv, a0);
      a1 = _mm512_fmadd_ps(load_weights_masked(w1 + full, tail), xv, a1);
      a2 = _mm512_fmadd_ps(load_weights_masked(w2 + full, tail), xv, a2);
      a3 = _mm512_fmadd_ps(load_weights_masked(w3 + full, tail), xv, a3);
    }
    const float base[4] = {accumulate ? y[r] : 0.0f, accumulate ? y[r + 1] : 0.0f,
                           accumulate ? y[r + 2] : 0.0f, accumulate ? y[r + 3] : 0.0f};
    y[r] = base[0] + _mm512_reduce_add_ps(a0);
    y[r + 1] = base[1] + _mm512_reduce_add_ps(a1);
    y[r + 2] = base[2] + _mm512_reduce_add_ps(a2);
    y[r + 3] = base[3] + _mm512_reduce_add_ps(a3);
  }
  for (; r < rows; ++r) {
    const W* w0 = w + ldw * r;
    __m512 a0 = _mm512_setzero_ps();
    for (int j = 0; j < full; j += 16) {
      a0 = _mm512_fmadd_ps(load_weights(w0 + j), _mm512_loadu_ps(x + j), a0);
    }
    if (tail) {
      a0 = _mm512_fmadd_ps(load_weights_masked(w0 + full, tail),
                           _mm512_maskz_loadu_ps(tail, x + full), a0);
    }
    y[r] = (accumulate ? y[r] : 0.0f) + _mm512_reduce_add_ps(a0);
  }
}
#else
inline float widen(float v) { return v; }
inline float widen(std::uint16_t v) { return from_bf16(v); }

template <typename W>
void gemv_portable(int rows, int cols, const W* w, std::ptrdiff_t ldw, const float* x, float* y,
                   bool accumulate) {
  for (int r = 0; r < rows; ++r) {
    const W* row = w + ldw * r;
    float sum = 0.0f;
    for (int j = 0; j < cols; ++j) sum += widen(row[j]) * x[j];
    y[r] = (accumulate ? y[r] : 0.0f) + sum;
  }
}
#endif

}  // namespace

void gemv(int rows, int cols, const float* w, std::ptrdiff_t ldw, const float* x, float* y,
          bool accumulate) {
#if SEEGRASP_AVX512
  gemv_avx512(rows, cols, w, ldw, x, y, accumulate);
#else
  gemv_portable(rows, cols, w, ldw, x, y, accumulate);
#endif
}

void gemv_bf16(int rows, int cols, const std::uint16_t* w, std::ptrdiff_t ldw, const float* x,
               float* y, bool accumulate) {
#if SEEGRASP_AVX512
  gemv_avx512(rows, cols, w, ldw, x, y, accumulate);
#else
  gemv_portable(rows, cols, w, ldw, x, y, accumulate);
#endif
}

void linear_forward(int batch, int in, int out, const float* x, int ldx, const float* weight,
                    int ldw, const float* bias, float* y, int ldy, Scratch& scratch) {
  for (int n = 0; n < batch; ++n) std::memcpy(y + std::size_t(n) * ldy, bias, sizeof(float) * out);
  gemm(false, true, batch, out, in, 1.0f, x, ldx, weight, ldw, 1.0f, y, ldy, scratch);
}

void linear_backward(int batch, int in, int out, const float* x, int ldx, const float* weight,
                     int ldw, const float* dy, int lddy, float* dweight, int lddw, float* dbias,
                     float* dx, int lddx, Scratch& scratch) {
  gemm(true, false, out, in, batch, 1.0f, dy, lddy, x, ldx, 1.0f, dweight, lddw, scratch);
  for (int o = 0; o < out; ++o) {
    double sum = 0.0;
    for (int n = 0; n < batch; ++n) sum += dy[std::size_t(n) * lddy + o];
    dbias[o] += static_cast<float>(sum);
  }
  if (dx != nullptr) {
    gemm(false, false, batch, in, out, 1.0f, dy, lddy, weight, ldw, 0.0f, dx, lddx, scratch);
  }
}

void relu_forward(std::span<const float> x, std::span<float> y) {
  for (std::size_t i = 0; i < x.size(); ++i) y[i] = x[i] > 0.0f ? x[i] : 0.0f;
}

void relu_backward(std::span<const float> y, std::span<float> dy) {
  for (std::size_t i = 0; i < y.size(); ++i) dy[i] = y[i] > 0.0f ? dy[i] : 0.0f;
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
