// The channels-last direct convolution of the tick (an implicit GEMM).
// A part of kernels_impl.hpp (see there), which includes it once per instruction set after the
// vector vocabulary (simd_*.hpp), its blocking constants and the earlier parts.

namespace seegrasp::nn::SEEGRASP_ISA {

// ---- convolution, channels last (HWC) ------------------------------------------------------
// Implicit GEMM: rows are output positions, columns output channels. Row i's input is
// input + p_in[p] (broadcast, one value per k at offset k_offset[k]), column j's weights a
// vector of the packed W^T; no unfolded copy of the input is ever made.

// C[rows x cols] (rows <= MR, cols <= NV * kW; row i at crow[i]) = init + sum_k
// arow[i][k_offset[k]] B[k][j], B[k][j] = b[brow(k) + (j / kW) * b_vec + j % kW], where brow(k)
// is k * kW, or b_rows[k] with kRowTable (the weight gradient's rows of dy).
template <int MR, int NV, bool kRowTable = false>
inline void conv_tile(int kc, const std::int32_t* k_offset, const float* const* arow,
                      const float* b, std::ptrdiff_t b_vec, float* const* crow, int rows,
                      int cols, Init init, const float* col_bias, bool relu,
                      const std::int32_t* b_rows = nullptr) {
  vf acc[MR][NV];
  const bool full = cols == NV * kW;
  // Only the last vector can be partial (NV = ceil(cols / kW)). The packed weights are padded to
  // whole vectors; the rows of dy (kRowTable) are not, so there it loads only its columns.
  const int tail = cols - (NV - 1) * kW;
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
    const float* bk = kRowTable ? b + b_rows[k] : b + k * kW;
#pragma GCC unroll 4
    for (int j = 0; j < NV - 1; ++j) bv[j] = vload(bk + j * b_vec);
    bv[NV - 1] = !kRowTable || full ? vload(bk + (NV - 1) * b_vec)
                                    : vload_n(bk + (NV - 1) * b_vec, tail);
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

// ---- weight gradient, channels last ------------------------------------------------------------
// The same implicit GEMM with the roles turned: rows are depths k, columns output channels, and
// the sum runs over positions: dW^T[k][o] += sum_p x[p_in[p] + k_offset[k]] dy[p_dy[p] + o].
// Register tiles as wide as the channels allow, with more rows where they are few
// (kWgradRows[nv]).
template <int NV>
void wgrad_block(const detail::WeightGradient& d, const float* x, const float* dy, float* dw,
                 int ld, int k_begin, int k_end, int o, int cols, int p0, int pc) {
  constexpr int MR = kWgradRows[NV];
  const float* arow[MR];
  float* crow[MR];
  for (int k0 = k_begin; k0 < k_end; k0 += MR) {
    const int rows = imin(MR, k_end - k0);
    for (int i = 0; i < MR; ++i) {
      const int k = k0 + imin(i, rows - 1);  // past the end: repeat the last row, unused
      arow[i] = x + d.k_offset[k];
      crow[i] = dw + std::ptrdiff_t(k) * ld + o;
    }
    conv_tile<MR, NV, true>(pc, d.p_in + p0, arow, dy + o, kW, crow, rows, cols, Init::Load,
                            nullptr, false, d.p_dy + p0);
  }
}

// wgrad_block<nv> for nv in [1, NV].
template <int NV>
void wgrad_nv(int nv, const detail::WeightGradient& d, const float* x, const float* dy, float* dw,
              int ld, int k_begin, int k_end, int o, int cols, int p0, int pc) {
  if constexpr (NV > 1) {
    if (nv < NV) {
      wgrad_nv<NV - 1>(nv, d, x, dy, dw, ld, k_begin, k_end, o, cols, p0, pc);
      return;
    }
  }
  wgrad_block<NV>(d, x, dy, dw, ld, k_begin, k_end, o, cols, p0, pc);
}

void conv_weight_gradient(const detail::WeightGradient& d, const float* x, const float* dy,
                          float* dw, int ld, int k_begin, int k_end) {
  constexpr int kCols = kConvNV * kW;
  for (int p0 = 0; p0 < d.positions; p0 += kWgradPositions) {
    const int pc = imin(kWgradPositions, d.positions - p0);
    for (int o = 0; o < d.out_channels; o += kCols) {
      const int cols = imin(kCols, d.out_channels - o);
      wgrad_nv<kConvNV>(ceil_div(cols, kW), d, x, dy, dw, ld, k_begin, k_end, o, cols, p0, pc);
    }
  }
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
