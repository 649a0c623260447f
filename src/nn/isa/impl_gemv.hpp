// Matrix-vector products with float32, bfloat16 or int8 weights.
// A part of kernels_impl.hpp (see there), which includes it once per instruction set after the
// vector vocabulary (simd_*.hpp), its blocking constants and the earlier parts.

namespace seegrasp::nn::SEEGRASP_ISA {

// ---- matrix-vector -------------------------------------------------------------------------
inline vf load_w(const float* p) { return vload(p); }
inline vf load_w(const std::uint16_t* p) { return vload_bf16(p); }
inline vf load_w(const std::int8_t* p) { return vload_s8(p); }
inline vf load_w_n(const float* p, int n) { return vload_n(p, n); }
inline vf load_w_n(const std::uint16_t* p, int n) { return vload_bf16_n(p, n); }
inline vf load_w_n(const std::int8_t* p, int n) { return vload_s8_n(p, n); }

// Four rows share each load of x, two accumulators per row keep the FMA pipes fed (the int8
// and bf16 rows are cheap to stream, so the head becomes compute-bound without them).
template <typename W>
void gemv_rows(int rows, int cols, const W* w, std::ptrdiff_t ldw, const float* scale,
               const float* x, float* y, bool accumulate) {
  constexpr int kStep = 2 * kW;
  const int full = cols / kStep * kStep;
  int r = 0;
  for (; r + 4 <= rows; r += 4) {
    const W* w0 = w + ldw * r;
    const W* w1 = w0 + ldw;
    const W* w2 = w1 + ldw;
    const W* w3 = w2 + ldw;
    vf a0 = vzero(), a1 = a0, a2 = a0, a3 = a0, b0 = a0, b1 = a0, b2 = a0, b3 = a0;
    int j = 0;
    for (; j < full; j += kStep) {
      const vf x0 = vload(x + j), x1 = vload(x + j + kW);
      a0 = vfma(load_w(w0 + j), x0, a0);
      a1 = vfma(load_w(w1 + j), x0, a1);
      a2 = vfma(load_w(w2 + j), x0, a2);
      a3 = vfma(load_w(w3 + j), x0, a3);
      b0 = vfma(load_w(w0 + j + kW), x1, b0);
      b1 = vfma(load_w(w1 + j + kW), x1, b1);
      b2 = vfma(load_w(w2 + j + kW), x1, b2);
      b3 = vfma(load_w(w3 + j + kW), x1, b3);
    }
    for (; j < cols; j += kW) {
      const int n = imin(kW, cols - j);
      const vf xv = vload_n(x + j, n);
      a0 = vfma(load_w_n(w0 + j, n), xv, a0);
      a1 = vfma(load_w_n(w1 + j, n), xv, a1);
      a2 = vfma(load_w_n(w2 + j, n), xv, a2);
      a3 = vfma(load_w_n(w3 + j, n), xv, a3);
    }
    const float sums[4] = {vsum(vadd(a0, b0)), vsum(vadd(a1, b1)), vsum(vadd(a2, b2)),
                           vsum(vadd(a3, b3))};
    for (int i = 0; i < 4; ++i) {
      const float s = scale ? sums[i] * scale[r + i] : sums[i];
      y[r + i] = (accumulate ? y[r + i] : 0.0f) + s;
    }
  }
  for (; r < rows; ++r) {
    const W* w0 = w + ldw * r;
    vf a0 = vzero(), b0 = a0;
    int j = 0;
    for (; j < full; j += kStep) {
      a0 = vfma(load_w(w0 + j), vload(x + j), a0);
      b0 = vfma(load_w(w0 + j + kW), vload(x + j + kW), b0);
    }
    for (; j < cols; j += kW) {
      const int n = imin(kW, cols - j);
      a0 = vfma(load_w_n(w0 + j, n), vload_n(x + j, n), a0);
    }
    const float sum = vsum(vadd(a0, b0));
    const float s = scale ? sum * scale[r] : sum;
    y[r] = (accumulate ? y[r] : 0.0f) + s;
  }
}

void gemv_f32(int rows, int cols, const float* w, std::ptrdiff_t ldw, const float* x, float* y,
              bool accumulate) {
  gemv_rows(rows, cols, w, ldw, nullptr, x, y, accumulate);
}
void gemv_bf16(int rows, int cols, const std::uint16_t* w, std::ptrdiff_t ldw, const float* x,
               float* y, bool accumulate) {
  gemv_rows(rows, cols, w, ldw, nullptr, x, y, accumulate);
}
void gemv_s8(int rows, int cols, const std::int8_t* w, std::ptrdiff_t ldw, const float* scale,
             const float* x, float* y, bool accumulate) {
  gemv_rows(rows, cols, w, ldw, scale, x, y, accumulate);
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
