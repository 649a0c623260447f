// The GEMM register tile, shared by the general GEMM and Winograd's products.
// A part of kernels_impl.hpp (see there), which includes it once per instruction set after the
// vector vocabulary (simd_*.hpp), its blocking constants and the earlier parts.

namespace seegrasp::nn::SEEGRASP_ISA {

// ---- the register tile ---------------------------------------------------------------------
// C[rows x cols] (rows <= MR, cols <= NV * kW) = init + sum_k A[k][i] B[k][j], with
// A[k][i] = a[k * a_step + i * a_row] and B[k][j] = b[k * b_step + (j / kW) * b_vec + j % kW].
// All MR rows of A and all NV vectors of B must be readable; only rows x cols of C are read or
// written.
template <int MR, int NV>
inline void tile(int kc, const float* a, std::ptrdiff_t a_step, std::ptrdiff_t a_row, const float* b,
                 std::ptrdiff_t b_step, std::ptrdiff_t b_vec, float* c, std::ptrdiff_t ldc,
                 int rows, int cols, Init init, const float* row_bias, bool relu) {
  vf acc[MR][NV];
  const bool full = rows == MR && cols == NV * kW;
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i) {
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) {
      if (init == Init::Zero || i >= rows) {
        acc[i][j] = vzero();
      } else if (init == Init::RowBias) {
        acc[i][j] = vset1(row_bias[i]);
      } else if (full) {
        acc[i][j] = vload(c + i * ldc + j * kW);
      } else {
        acc[i][j] = vload_n(c + i * ldc + j * kW, imax(0, imin(kW, cols - j * kW)));
      }
    }
  }
  for (int k = 0; k < kc; ++k) {
    vf bv[NV];
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) bv[j] = vload(b + k * b_step + j * b_vec);
    const float* ak = a + k * a_step;
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      const vf ai = vset1(ak[i * a_row]);
#pragma GCC unroll 4
      for (int j = 0; j < NV; ++j) acc[i][j] = vfma(ai, bv[j], acc[i][j]);
    }
  }
  if (relu) {
    const vf zero = vzero();
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
#pragma GCC unroll 4
      for (int j = 0; j < NV; ++j) acc[i][j] = vmax(acc[i][j], zero);
    }
  }
  if (full) {
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
#pragma GCC unroll 4
      for (int j = 0; j < NV; ++j) vstore(c + i * ldc + j * kW, acc[i][j]);
    }
    return;
  }
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < NV; ++j) {
      const int n = cols - j * kW;
      if (n >= kW) {
        vstore(c + i * ldc + j * kW, acc[i][j]);
      } else if (n > 0) {
        vstore_n(c + i * ldc + j * kW, acc[i][j], n);
      }
    }
  }
}

// tile<MR, nv> for nv in [1, kNV] (narrower tiles at the right edge of a matrix whose B has no
// columns beyond it).
template <int MR, int NV>
inline void tile_nv(int nv, int kc, const float* a, std::ptrdiff_t a_step, std::ptrdiff_t a_row,
                    const float* b, std::ptrdiff_t b_step, std::ptrdiff_t b_vec, float* c,
                    std::ptrdiff_t ldc, int rows, int cols, Init init, const float* row_bias,
                    bool relu) {
  if constexpr (NV > 1) {
    if (nv < NV) {
      tile_nv<MR, NV - 1>(nv, kc, a, a_step, a_row, b, b_step, b_vec, c, ldc, rows, cols, init,
                          row_bias, relu);
      return;
    }
  }
  tile<MR, NV>(kc, a, a_step, a_row, b, b_step, b_vec, c, ldc, rows, cols, init, row_bias, relu);
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
