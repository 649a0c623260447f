// The vector kernels, written once over the small vector vocabulary of simd_*.hpp and compiled
// once per instruction set by kernels_<isa>.cpp. No include guard: each of those files includes
// it once, after defining
//   SEEGRASP_ISA           the namespace of this copy (isa_avx512, ...)
//   kMR, kNV               the GEMM register tile: kMR rows of C x kNV vectors of kW columns
//   kKC, kMC, kNC          GEMM blocking: depth, rows and columns per packed block
//   kConvMR, kConvNV, kConvKC   the same for the channels-last convolution
//   kWinoMR, kWinoNV       and for Winograd's products
// and including its simd_*.hpp.
//
// Everything here lives in that per-ISA namespace and uses no standard-library templates, so no
// function compiled with wider instructions can be merged by the linker with a copy that other
// code calls on a CPU without them.
//
// Arithmetic order: every output element is a sum over k in increasing order, in one vector
// lane, whatever the tile it falls in, the thread that computes it or the part of the range a
// caller asks for. Results therefore do not depend on how callers split the work.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "../kernel_table.hpp"

namespace seegrasp::nn::SEEGRASP_ISA {

using detail::WinogradGeometry;

constexpr int kNR = kNV * kW;
static_assert(kMC % kMR == 0 && kNC % kNR == 0, "blocks hold whole tiles");

inline int imin(int a, int b) { return a < b ? a : b; }
inline int imax(int a, int b) { return a > b ? a : b; }
inline int ceil_div(int a, int b) { return (a + b - 1) / b; }
inline int round_up(int a, int b) { return ceil_div(a, b) * b; }

enum class Init { Zero, Load, RowBias };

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

// ---- general GEMM ----------------------------------------------------------------------------
// op(A) block [ic, ic + mcb) x [pc, pc + kcb) into panels [kcb][kMR], scaled by alpha. A
// non-transposed A is read across its rows: whole kW x kW blocks go through a register
// transpose when panels tile a vector (kW a multiple of kMR), the rest element by element.
void pack_a(bool trans, const float* a, int lda, int ic, int mcb, int pc, int kcb, float alpha,
            float* dst) {
  constexpr bool kTransposeBlocks = kW % kMR == 0;
  const int rows_fast = (!trans && kTransposeBlocks) ? mcb / kW * kW : 0;
  const int k_fast = (!trans && kTransposeBlocks) ? kcb / kW * kW : 0;
  if (rows_fast > 0 && k_fast > 0) {
    alignas(64) float block[kW * kW];
    const vf scale = vset1(alpha);
    for (int i0 = 0; i0 < rows_fast; i0 += kW) {
      for (int k = 0; k < k_fast; k += kW) {
        vtranspose(a + std::ptrdiff_t(ic + i0) * lda + pc + k, lda, block, kW);
        for (int kk = 0; kk < kW; ++kk) {
          const vf v = vmul(vload(block + kk * kW), scale);
          vstore(block + kk * kW, v);
          for (int c = 0; c < kW; c += kMR) {
            float* d = dst + std::ptrdiff_t((i0 + c) / kMR) * kcb * kMR + (k + kk) * kMR;
            std::memcpy(d, block + kk * kW + c, sizeof(float) * kMR);
          }
        }
      }
    }
  }
  for (int i0 = 0; i0 < mcb; i0 += kMR) {
    const int rows = imin(kMR, mcb - i0);
    for (int k = 0; k < kcb; ++k) {
      if (i0 < rows_fast && k < k_fast) continue;  // done above
      float* d = dst + k * kMR;
      if (trans) {
        const float* src = a + std::ptrdiff_t(pc + k) * lda + ic + i0;
        for (int i = 0; i < rows; ++i) d[i] = alpha * src[i];
      } else {
        const float* src = a + std::ptrdiff_t(ic + i0) * lda + pc + k;
        for (int i = 0; i < rows; ++i) d[i] = alpha * src[std::ptrdiff_t(i) * lda];
      }
      for (int i = rows; i < kMR; ++i) d[i] = 0.0f;
    }
    dst += std::ptrdiff_t(kcb) * kMR;
  }
}

// op(B) block [pc, pc + kcb) x [jc, jc + ncb) into panels [kcb][kNR].
void pack_b(bool trans, const float* b, int ldb, int pc, int kcb, int jc, int ncb, float* dst) {
  for (int j0 = 0; j0 < ncb; j0 += kNR) {
    const int cols = imin(kNR, ncb - j0);
    for (int k = 0; k < kcb; ++k) {
      float* d = dst + k * kNR;
      if (trans) {
        // Whole kW x kW blocks go through a register transpose (below).
        const float* src = b + std::ptrdiff_t(jc + j0) * ldb + pc + k;
        const int done = (k < kcb / kW * kW) ? cols / kW * kW : 0;
        for (int j = done; j < cols; ++j) d[j] = src[std::ptrdiff_t(j) * ldb];
      } else {
        std::memcpy(d, b + std::ptrdiff_t(pc + k) * ldb + jc + j0, sizeof(float) * cols);
      }
      for (int j = cols; j < kNR; ++j) d[j] = 0.0f;
    }
    if (trans) {
      for (int k = 0; k + kW <= kcb; k += kW) {
        for (int j = 0; j + kW <= cols; j += kW) {
          vtranspose(b + std::ptrdiff_t(jc + j0 + j) * ldb + pc + k, ldb, dst + k * kNR + j, kNR);
        }
      }
    }
    dst += std::ptrdiff_t(kcb) * kNR;
  }
}

std::size_t gemm_workspace(int m, int n, int k) {
  if (m <= 0 || n <= 0 || k <= 0) return 0;
  const std::size_t kcb = std::size_t(imin(k, kKC));
  return kcb * std::size_t(round_up(imin(m, kMC), kMR)) +
         kcb * std::size_t(round_up(imin(n, kNC), kNR));
}

void gemm(bool trans_a, bool trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc, float* workspace) {
  if (m <= 0 || n <= 0) return;
  if (beta == 0.0f) {
    for (int i = 0; i < m; ++i) std::memset(c + std::ptrdiff_t(i) * ldc, 0, sizeof(float) * n);
  } else if (beta != 1.0f) {
    for (int i = 0; i < m; ++i) {
      float* row = c + std::ptrdiff_t(i) * ldc;
      for (int j = 0; j < n; ++j) row[j] *= beta;
    }
  }
  if (k <= 0 || alpha == 0.0f) return;
  const int kc_max = imin(k, kKC);
  float* packed_a = workspace;
  float* packed_b = workspace + std::ptrdiff_t(kc_max) * round_up(imin(m, kMC), kMR);
  for (int jc = 0; jc < n; jc += kNC) {
    const int ncb = imin(kNC, n - jc);
    for (int pc = 0; pc < k; pc += kKC) {
      const int kcb = imin(kKC, k - pc);
      pack_b(trans_b, b, ldb, pc, kcb, jc, ncb, packed_b);
      for (int ic = 0; ic < m; ic += kMC) {
        const int mcb = imin(kMC, m - ic);
        pack_a(trans_a, a, lda, ic, mcb, pc, kcb, alpha, packed_a);
        for (int j0 = 0; j0 < ncb; j0 += kNR) {
          const float* bp = packed_b + std::ptrdiff_t(j0 / kNR) * kcb * kNR;
          for (int i0 = 0; i0 < mcb; i0 += kMR) {
            const float* ap = packed_a + std::ptrdiff_t(i0 / kMR) * kcb * kMR;
            tile<kMR, kNV>(kcb, ap, kMR, 1, bp, kNR, kW,
                           c + std::ptrdiff_t(ic + i0) * ldc + jc + j0, ldc,
                           imin(kMR, mcb - i0), imin(kNR, ncb - j0), Init::Load, nullptr, false);
          }
        }
      }
    }
  }
}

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

// ---- convolution, channels last (HWC) ------------------------------------------------------
// Implicit GEMM: rows are output positions, columns output channels. Row i's input is
// input + p_in[p] (broadcast, one value per k at offset k_offset[k]), column j's weights a
// vector of the packed W^T; no unfolded copy of the input is ever made.

// C[rows x cols] (rows <= MR, cols <= NV * kW; row i at crow[i]) = init + sum_k
// arow[i][k_offset[k]] B[k][j], B[k][j] = b[k * kW + (j / kW) * b_vec + j % kW].
template <int MR, int NV>
inline void conv_tile(int kc, const std::int32_t* k_offset, const float* const* arow,
                      const float* b, std::ptrdiff_t b_vec, float* const* crow, int rows,
                      int cols, Init init, const float* col_bias, bool relu) {
  vf acc[MR][NV];
  const bool full = cols == NV * kW;
#pragma GCC unroll 4
  for (int j = 0; j < NV; ++j) {
    const int n = imax(0, imin(kW, cols - j * kW));
    const vf bias = init == Init::RowBias ? (full ? vload(col_bias + j * kW)
                                                  : vload_n(col_bias + j * kW, n))
                                          : vzero();
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      if (init == Init::Load && i < rows) {
        acc[i][j] = full ? vload(crow[i] + j * kW) : vload_n(crow[i] + j * kW, n);
      } else {
        acc[i][j] = bias;
      }
    }
  }
  const float* rows_at[MR];
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i) rows_at[i] = arow[i];
  for (int k = 0; k < kc; ++k) {
    const std::int32_t off = k_offset[k];
    vf bv[NV];
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) bv[j] = vload(b + k * kW + j * b_vec);
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      const vf ai = vset1(rows_at[i][off]);
#pragma GCC unroll 4
      for (int j = 0; j < NV; ++j) acc[i][j] = vfma(ai, bv[j], acc[i][j]);
    }
  }
  const vf zero = vzero();
  for (int i = 0; i < rows; ++i) {
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) {
      const vf v = relu ? vmax(acc[i][j], zero) : acc[i][j];
      const int n = cols - j * kW;
      if (n >= kW) {
        vstore(crow[i] + j * kW, v);
      } else if (n > 0) {
        vstore_n(crow[i] + j * kW, v, n);
      }
    }
  }
}

template <int MR, int NV>
inline void conv_tile_nv(int nv, int kc, const std::int32_t* k_offset, const float* const* arow,
                         const float* b, std::ptrdiff_t b_vec, float* const* crow, int rows,
                         int cols, Init init, const float* col_bias, bool relu) {
  if constexpr (NV > 1) {
    if (nv < NV) {
      conv_tile_nv<MR, NV - 1>(nv, kc, k_offset, arow, b, b_vec, crow, rows, cols, init, col_bias,
                               relu);
      return;
    }
  }
  conv_tile<MR, NV>(kc, k_offset, arow, b, b_vec, crow, rows, cols, init, col_bias, relu);
}

int conv_strips(int out_channels) { return ceil_div(out_channels, kW); }

std::size_t conv_weights_floats(int out_channels, int depth) {
  return std::size_t(conv_strips(out_channels)) * kW * depth;
}

// W^T in k blocks of kConvKC, each [strip][k][kW]; k runs over (ky, kx, c), the input's order.
void conv_pack_weights(int out_channels, int in_channels, int kernel, const float* weight,
                       float* packed) {
  const int depth = in_channels * kernel * kernel, s = conv_strips(out_channels);
  for (int k0 = 0; k0 < depth; k0 += kConvKC) {
    const int kcb = imin(kConvKC, depth - k0);
    float* block = packed + std::ptrdiff_t(k0) * s * kW;
    for (int strip = 0; strip < s; ++strip) {
      for (int kk = 0; kk < kcb; ++kk) {
        const int k = k0 + kk, c = k % in_channels, kx = (k / in_channels) % kernel,
                  ky = k / (in_channels * kernel);
        float* d = block + (std::ptrdiff_t(strip) * kcb + kk) * kW;
        for (int l = 0; l < kW; ++l) {
          const int co = strip * kW + l;
          d[l] = co < out_channels
                     ? weight[((std::ptrdiff_t(co) * in_channels + c) * kernel + ky) * kernel + kx]
                     : 0.0f;
        }
      }
    }
  }
}

void conv_direct(const detail::DirectConv& d, const float* packed, const float* bias,
                 const float* input, float* output, int p_begin, int p_end, int o_begin,
                 int o_end, bool relu) {
  constexpr int kCols = kConvNV * kW;
  const int s = conv_strips(d.out_channels);
  const int blocks = ceil_div(d.depth, kConvKC);
  const float* arow[kConvMR];
  float* crow[kConvMR];
  for (int kb = 0; kb < blocks; ++kb) {
    const int k0 = kb * kConvKC, kcb = imin(kConvKC, d.depth - k0);
    const float* block = packed + std::ptrdiff_t(k0) * s * kW;
    const Init init = kb == 0 ? Init::RowBias : Init::Load;
    const bool last = kb + 1 == blocks;
    for (int o = o_begin; o < o_end; o += kCols) {
      const int cols = imin(kCols, o_end - o);
      const float* b = block + std::ptrdiff_t(o / kW) * kcb * kW;
      for (int p0 = p_begin; p0 < p_end; p0 += kConvMR) {
        const int rows = imin(kConvMR, p_end - p0);
        for (int i = 0; i < kConvMR; ++i) {
          const int p = p0 + imin(i, rows - 1);  // past the end: repeat the last row, unused
          arow[i] = input + d.p_in[p];
          crow[i] = output + d.p_out[p] + o;
        }
        conv_tile_nv<kConvMR, kConvNV>(ceil_div(cols, kW), kcb, d.k_offset + k0, arow, b,
                                       std::ptrdiff_t(kcb) * kW, crow, rows, cols, init, bias + o,
                                       relu && last);
      }
    }
  }
}

// ---- max pool, channels last -----------------------------------------------------------------
// PyTorch's NaN rule (a NaN in the window wins): max, then x where x is NaN.
inline vf max_keep_nan(vf acc, vf x) { return vblend_nan(vmax(x, acc), x); }

void maxpool_hwc(const detail::PoolHwc& p, const float* x, float* y, int c_begin, int c_end) {
  for (int oy = 0; oy < p.out_height; ++oy) {
    for (int ox = 0; ox < p.out_width; ++ox) {
      const float* window = x + std::ptrdiff_t(oy * p.stride) * p.in_row +
                            std::ptrdiff_t(ox * p.stride) * p.channels;
      float* out = y + std::ptrdiff_t(oy) * p.out_row + std::ptrdiff_t(ox) * p.channels;
      for (int c = c_begin; c < c_end; c += kW) {
        const int n = imin(kW, c_end - c);
        vf acc = vload_n(window + c, n);
        for (int ky = 0; ky < p.kernel; ++ky) {
          for (int kx = 0; kx < p.kernel; ++kx) {
            acc = max_keep_nan(acc, vload_n(window + std::ptrdiff_t(ky) * p.in_row +
                                                std::ptrdiff_t(kx) * p.channels + c,
                                            n));
          }
        }
        vstore_n(out + c, acc, n);
      }
    }
  }
}

// ---- max pool, planar (the training branch), with argmax ----------------------------------------
// Output pixels of a row in vectors; each window offset is one gather of the lanes' inputs.
// PyTorch's rule, as layers::maxpool_forward states it: strictly greater wins (the first maximum
// in row-major window order is kept) and a NaN always wins.
void maxpool_chw(const layers::PoolShape& s, const float* x, float* y, std::int32_t* argmax,
                 int c_begin, int c_end) {
  const int w = s.in_width, oh = s.out_height(), ow = s.out_width();
  std::int32_t lane_offset[kW];
  for (int l = 0; l < kW; ++l) lane_offset[l] = l * s.stride;
  const vi lanes = vload_index(lane_offset);
  for (int c = c_begin; c < c_end; ++c) {
    const float* plane = x + std::size_t(c) * s.in_height * w;
    float* out = y + std::size_t(c) * oh * ow;
    std::int32_t* arg = argmax ? argmax + std::size_t(c) * oh * ow : nullptr;
    for (int oy = 0; oy < oh; ++oy) {
      for (int ox = 0; ox < ow; ox += kW) {
        const int n = imin(kW, ow - ox);
        const int base = oy * s.stride * w + ox * s.stride;
        vf best = vgather_n(plane + base, lanes, n);
        vi where = vadd_index(vset1_index(base), lanes);
        for (int ky = 0; ky < s.kernel; ++ky) {
          for (int kx = 0; kx < s.kernel; ++kx) {
            if (ky == 0 && kx == 0) continue;
            const int at = base + ky * w + kx;
            const vf v = vgather_n(plane + at, lanes, n);
            const vm better = vor_mask(vgt(v, best), visnan(v));
            best = vselect(better, v, best);
            where = vselect_index(better, vadd_index(vset1_index(at), lanes), where);
          }
        }
        vstore_n(out + oy * ow + ox, best, n);
        if (arg) vstore_index_n(arg + oy * ow + ox, where, n);
      }
    }
  }
}

// ---- Winograd, channels last -----------------------------------------------------------------
// U per xi as panels of kWinoNV vectors of output channels, [panel][in_channel][width] (the
// last panel narrower when the padded channel count is not a whole number of panels): the
// products stream each panel front to back.
std::size_t winograd_weights_floats(const WinogradGeometry& g) {
  return std::size_t(g.alpha) * g.alpha * g.out_channels_padded() * g.in_channels;
}

void winograd_pack_weights(const WinogradGeometry& g, const float* weight, float* packed) {
  constexpr int kCols = kWinoNV * kW;
  const int a = g.alpha, r = g.r, cin = g.in_channels, padded = g.out_channels_padded();
  std::memset(packed, 0, sizeof(float) * winograd_weights_floats(g));
  double gw[16 * 16];
  for (int co = 0; co < g.out_channels; ++co) {
    const int panel = co / kCols, width = imin(kCols, padded - panel * kCols);
    for (int ci = 0; ci < cin; ++ci) {
      const float* f = weight + (std::ptrdiff_t(co) * cin + ci) * r * r;
      // gw = G f (alpha x r), then U = gw G^T (alpha x alpha), in double.
      for (int i = 0; i < a; ++i) {
        for (int l = 0; l < r; ++l) {
          double sum = 0.0;
          for (int k = 0; k < r; ++k) sum += double(g.g[i * r + k]) * f[k * r + l];
          gw[i * r + l] = sum;
        }
      }
      for (int i = 0; i < a; ++i) {
        for (int j = 0; j < a; ++j) {
          double sum = 0.0;
          for (int l = 0; l < r; ++l) sum += gw[i * r + l] * double(g.g[j * r + l]);
          const std::size_t xi = std::size_t(i) * a + j;
          packed[xi * padded * cin + std::size_t(panel) * kCols * cin + std::size_t(ci) * width +
                 (co - panel * kCols)] = static_cast<float>(sum);
        }
      }
    }
  }
}

// V[xi][t][c] = (B^T d_t B)[xi] for tiles [t_begin, t_end), every channel; d_t is tile t's
// alpha x alpha window of the zero-padded input (its top-left at x + tile origin).
template <int A>
void winograd_input_t(const WinogradGeometry& g, const float* x, int t_begin, int t_end,
                      float* v) {
  const int cin = g.in_channels, ts = g.tile_stride;
  const float* bt = g.bt;
  const std::size_t xi_stride = std::size_t(ts) * cin;
  for (int t = t_begin; t < t_end; ++t) {
    float* out = v + std::size_t(t) * cin;
    if (t >= g.tiles) {  // padding tiles: zeros, so that their (unused) products stay finite
      for (int xi = 0; xi < A * A; ++xi) std::memset(out + xi * xi_stride, 0, sizeof(float) * cin);
      continue;
    }
    const int ty = t / g.tiles_x, tx = t % g.tiles_x;
    const float* window =
        x + std::ptrdiff_t(ty * g.m) * g.in_row + std::ptrdiff_t(tx * g.m) * cin;
    for (int c = 0; c < cin; c += kW) {
      const int n = imin(kW, cin - c);
      vf tmp[A][A];  // tmp[u][b] = sum_w d[u][w] B^T[b][w]
      for (int u = 0; u < A; ++u) {
        vf d[A];
#pragma GCC unroll 8
        for (int w = 0; w < A; ++w) {
          d[w] = vload_n(window + std::ptrdiff_t(u) * g.in_row + std::ptrdiff_t(w) * cin + c, n);
        }
#pragma GCC unroll 8
        for (int b = 0; b < A; ++b) {
          vf acc = vmul(vset1(bt[b * A]), d[0]);
#pragma GCC unroll 8
          for (int w = 1; w < A; ++w) acc = vfma(vset1(bt[b * A + w]), d[w], acc);
          tmp[u][b] = acc;
        }
      }
      for (int a = 0; a < A; ++a) {
#pragma GCC unroll 8
        for (int b = 0; b < A; ++b) {
          vf acc = vmul(vset1(bt[a * A]), tmp[0][b]);
#pragma GCC unroll 8
          for (int u = 1; u < A; ++u) acc = vfma(vset1(bt[a * A + u]), tmp[u][b], acc);
          vstore_n(out + (a * A + b) * xi_stride + c, acc, n);
        }
      }
    }
  }
}

void winograd_input(const WinogradGeometry& g, const float* x, int t_begin, int t_end, float* v) {
  switch (g.alpha) {
    case 4: winograd_input_t<4>(g, x, t_begin, t_end, v); break;
    case 6: winograd_input_t<6>(g, x, t_begin, t_end, v); break;
    case 7: winograd_input_t<7>(g, x, t_begin, t_end, v); break;
    case 8: winograd_input_t<8>(g, x, t_begin, t_end, v); break;
    default: break;  // the caller builds only these (winograd.cpp)
  }
}

// M[xi] = V[xi] U[xi]: tiles x output channels [o_begin, o_end) (o_begin a multiple of
// wino_cols), depth in_channels.
void winograd_multiply(const WinogradGeometry& g, const float* v, const float* u, float* mbuf,
                       int o_begin, int o_end) {
  constexpr int kCols = kWinoNV * kW;
  const int ts = g.tile_stride, cin = g.in_channels, ldm = g.out_channels_padded();
  const int a2 = g.alpha * g.alpha;
  // M is [tile][xi][channel]: each tile's products lie together for the output transform.
  for (int xi = 0; xi < a2; ++xi) {
    const float* vx = v + std::size_t(xi) * ts * cin;
    const float* ux = u + std::size_t(xi) * ldm * cin;
    float* mx = mbuf + std::size_t(xi) * ldm;
    for (int o = o_begin; o < o_end; o += kCols) {
      const int cols = imin(kCols, o_end - o), width = imin(kCols, ldm - o);
      const float* b = ux + std::size_t(o) * cin;
      for (int t0 = 0; t0 < g.tiles; t0 += kWinoMR) {
        tile_nv<kWinoMR, kWinoNV>(ceil_div(cols, kW), cin, vx + std::size_t(t0) * cin, 1, cin, b,
                                  width, kW, mx + std::size_t(t0) * a2 * ldm + o,
                                  std::ptrdiff_t(a2) * ldm, imin(kWinoMR, g.tiles - t0), cols,
                                  Init::Zero, nullptr, false);
      }
    }
  }
}

// y at pixel (oy, ox), channel o: y[oy * out_row + ox * out_channels + o] = (A^T M A)[...] +
// bias, max(., 0) if relu; output channels [o_begin, o_end).
template <int A, int M>
void winograd_output_t(const WinogradGeometry& g, const float* mbuf, const float* bias, float* y,
                       int o_begin, int o_end, bool relu) {
  const int ldm = g.out_channels_padded(), cout = g.out_channels;
  const float* at = g.at;
  const std::size_t xi_stride = ldm;
  for (int t = 0; t < g.tiles; ++t) {
    const int ty = t / g.tiles_x, tx = t % g.tiles_x;
    const int rows = imin(M, g.height - ty * M), cols = imin(M, g.width - tx * M);
    float* tile_out = y + std::ptrdiff_t(ty * M) * g.out_row + std::ptrdiff_t(tx * M) * cout;
    for (int o = o_begin; o < o_end; o += kW) {
      const int n = imin(kW, o_end - o);
      const float* mt = mbuf + std::size_t(t) * A * A * ldm + o;
      vf tmp[M][A];  // tmp[i][b] = sum_a A^T[i][a] M[a][b]
#pragma GCC unroll 8
      for (int b = 0; b < A; ++b) {
        vf col[A];
#pragma GCC unroll 8
        for (int a = 0; a < A; ++a) col[a] = vload(mt + (a * A + b) * xi_stride);
#pragma GCC unroll 8
        for (int i = 0; i < M; ++i) {
          vf acc = vmul(vset1(at[i * A]), col[0]);
#pragma GCC unroll 8
          for (int a = 1; a < A; ++a) acc = vfma(vset1(at[i * A + a]), col[a], acc);
          tmp[i][b] = acc;
        }
      }
      const vf bv = vload_n(bias + o, n);
      for (int i = 0; i < rows; ++i) {
        for (int j = 0; j < cols; ++j) {
          vf acc = bv;
#pragma GCC unroll 8
          for (int b = 0; b < A; ++b) acc = vfma(vset1(at[j * A + b]), tmp[i][b], acc);
          if (relu) acc = vmax(acc, vzero());
          vstore_n(tile_out + std::ptrdiff_t(i) * g.out_row + std::ptrdiff_t(j) * cout + o, acc,
                   n);
        }
      }
    }
  }
}

void winograd_output(const WinogradGeometry& g, const float* m, const float* bias, float* y,
                     int o_begin, int o_end, bool relu) {
  if (g.alpha == 4 && g.m == 2) {
    winograd_output_t<4, 2>(g, m, bias, y, o_begin, o_end, relu);
  } else if (g.alpha == 6 && g.m == 4) {
    winograd_output_t<6, 4>(g, m, bias, y, o_begin, o_end, relu);
  } else if (g.alpha == 6 && g.m == 2) {
    winograd_output_t<6, 2>(g, m, bias, y, o_begin, o_end, relu);
  } else if (g.alpha == 7 && g.m == 3) {
    winograd_output_t<7, 3>(g, m, bias, y, o_begin, o_end, relu);
  } else if (g.alpha == 8 && g.m == 6) {
    winograd_output_t<8, 6>(g, m, bias, y, o_begin, o_end, relu);
  }
}

// ---- the table -------------------------------------------------------------------------------
detail::KernelTable make_table(KernelIsa isa) {
  detail::KernelTable t;
  t.isa = isa;
  t.lanes = kW;
  t.mr = kMR;
  t.nr = kNR;
  t.kc = kKC;
  t.conv_rows = kConvMR;
  t.conv_cols = kConvNV * kW;
  t.wino_rows = kWinoMR;
  t.wino_cols = kWinoNV * kW;
  t.gemm_workspace = gemm_workspace;
  t.gemm = gemm;
  t.gemv_f32 = gemv_f32;
  t.gemv_bf16 = gemv_bf16;
  t.gemv_s8 = gemv_s8;
  t.conv_weights_floats = conv_weights_floats;
  t.conv_pack_weights = conv_pack_weights;
  t.conv_direct = conv_direct;
  t.maxpool_hwc = maxpool_hwc;
  t.maxpool_chw = maxpool_chw;
  t.winograd_weights_floats = winograd_weights_floats;
  t.winograd_pack_weights = winograd_pack_weights;
  t.winograd_input = winograd_input;
  t.winograd_multiply = winograd_multiply;
  t.winograd_output = winograd_output;
  return t;
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
