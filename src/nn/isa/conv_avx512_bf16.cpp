// The bfloat16 convolutions of mixed-precision training (AVX-512 BF16), channels last: the same
// implicit GEMMs as the float32 training branch (impl_conv_hwc.hpp), with vdpbf16ps summing two
// products per lane. Compiled with -mavx512bf16 (src/nn/CMakeLists.txt); used only where CPUID
// reports it.
//
// Pairs: a dot-product instruction multiplies pairs of consecutive depth values. The direct
// convolution pairs depth within each kernel row: per ky the (kx, c) values of a window row are
// consecutive in an HWC map, so a pair is one 32-bit load from a bf16 copy of the map; a row of
// odd length gets a last pair whose second value is the next pixel's, weighted 0. The weight
// gradient sums over positions instead, so it pairs neighbouring output positions: a "pair map"
// holds x[e] and x[e + stride * channels] side by side, and the output gradient is interleaved
// the same way (an odd last position pairs with 0).
//
// Every output element is a sum over its pairs in a fixed order in one lane, whatever the tile,
// block or caller's split it falls in.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "../kernel_table.hpp"
#include "simd_avx512_bf16.hpp"

namespace seegrasp::nn::isa_avx512_bf16 {
namespace {

// The direct tile: 6 positions x 4 vectors of output channels (as the float32 copy); blocks of
// 64 depth pairs (a 64-channel strip of a block is 16 KB). The weight gradient: rows of depth x
// vectors of channels, more rows where the channels are few; 64 position pairs per pass.
constexpr int kMR = 6, kNV = 4, kPairBlock = 64, kGradPairs = 64;
constexpr int kGradRows[] = {0, 12, 12, 8, 6};

enum class Init { Load, Bias };

inline std::uint32_t load32(const void* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// ---- conversions ------------------------------------------------------------------------------
void to_bf16(const float* x, std::uint16_t* y, std::size_t n) {
  std::size_t i = 0;
  for (; i + kW <= n; i += kW) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(y + i),
                        (__m256i)_mm512_cvtneps_pbh(_mm512_loadu_ps(x + i)));
  }
  if (i < n) {
    const int rest = int(n - i);
    _mm256_mask_storeu_epi16(y + i, lanes_mask(rest),
                             (__m256i)_mm512_cvtneps_pbh(load_n(x + i, rest)));
  }
}

void pair_bf16(const float* x, std::size_t n, std::ptrdiff_t partner, std::uint32_t* y) {
  for (std::size_t i = 0; i < n; i += kW) {
    const int count = int(n - i < std::size_t(kW) ? n - i : kW);
    const std::ptrdiff_t beyond = std::ptrdiff_t(n) - std::ptrdiff_t(i) - partner;
    const __m512 hi = load_n(x + i + partner, imin(count, int(imax(0, int(beyond)))));
    _mm512_mask_storeu_epi32(y + i, lanes_mask(count), interleave_pairs(load_n(x + i, count), hi));
  }
}

void interleave_bf16(const float* a, const float* b, int n, std::uint32_t* out) {
  for (int c = 0; c < n; c += kW) {
    const int count = imin(kW, n - c);
    const __m512 hi = b != nullptr ? load_n(b + c, count) : _mm512_setzero_ps();
    _mm512_mask_storeu_epi32(out + c, lanes_mask(count), interleave_pairs(load_n(a + c, count), hi));
  }
}

// ---- weights ------------------------------------------------------------------------------------
// Depth pairs of a kernel: per ky, ceil(kernel * in_channels / 2) pairs of the (kx, c) row.
int pairs_of(int in_channels, int kernel) { return kernel * ((kernel * in_channels + 1) / 2); }

std::size_t weights_words(int out_channels, int in_channels, int kernel) {
  return std::size_t(ceil_div(out_channels, kW)) * kW * pairs_of(in_channels, kernel);
}

// The weight of depth element e (0 past the row) of kernel row ky, output channel co.
float weight_at(const float* w, int co, int in_channels, int kernel, int ky, int e) {
  if (e >= kernel * in_channels) return 0.0f;
  const int kx = e / in_channels, c = e % in_channels;
  return w[((std::ptrdiff_t(co) * in_channels + c) * kernel + ky) * kernel + kx];
}

// Blocks of kPairBlock pairs, each [strip of 16 channels][pair][16 words].
void pack_weights(int out_channels, int in_channels, int kernel, const float* weight,
                  std::uint32_t* packed) {
  const int row_pairs = (kernel * in_channels + 1) / 2, pairs = kernel * row_pairs;
  const int strips = ceil_div(out_channels, kW);
  alignas(64) float lo[kW], hi[kW];
  for (int p0 = 0; p0 < pairs; p0 += kPairBlock) {
    const int pcb = imin(kPairBlock, pairs - p0);
    std::uint32_t* block = packed + std::ptrdiff_t(p0) * strips * kW;
    for (int s = 0; s < strips; ++s) {
      for (int pp = 0; pp < pcb; ++pp) {
        const int pair = p0 + pp, ky = pair / row_pairs, e = 2 * (pair % row_pairs);
        for (int l = 0; l < kW; ++l) {
          const int co = s * kW + l;
          lo[l] = co < out_channels ? weight_at(weight, co, in_channels, kernel, ky, e) : 0.0f;
          hi[l] = co < out_channels ? weight_at(weight, co, in_channels, kernel, ky, e + 1) : 0.0f;
        }
        _mm512_storeu_si512(block + (std::ptrdiff_t(s) * pcb + pp) * kW,
                            interleave_pairs(_mm512_load_ps(lo), _mm512_load_ps(hi)));
      }
    }
  }
}

// ---- the register tile --------------------------------------------------------------------------
// C[rows x cols] (row i at crow[i]) = init + sum_j pair(arow[i] + a_off[j]) . B[j], B[j] at
// b + b_rows[j] (kRowTable) or b + j * kW, its vectors b_vec words apart. A is uint16 (a bf16
// map: the pair is the 32-bit word at the element) or uint32 (a pair map).
template <int MR, int NV, typename A, bool kRowTable>
inline void tile(int count, const std::int32_t* a_off, const A* const* arow,
                 const std::uint32_t* b, std::ptrdiff_t b_vec, const std::int32_t* b_rows,
                 float* const* crow, int rows, int cols, Init init, const float* bias,
                 bool relu) {
  __m512 acc[MR][NV];
  // Only the last vector can be partial (NV = ceil(cols / kW)). The packed weights are padded to
  // whole vectors; the pair rows of dy (kRowTable) are not, so there it loads only its columns.
  const bool full = cols == NV * kW;
  const __mmask16 tail = lanes_mask(cols - (NV - 1) * kW);
#pragma GCC unroll 4
  for (int j = 0; j < NV; ++j) {
    const int n = imin(kW, cols - j * kW);
    const __m512 start = init == Init::Bias ? load_n(bias + j * kW, n) : _mm512_setzero_ps();
#pragma GCC unroll 12
    for (int i = 0; i < MR; ++i) {
      acc[i][j] = (init == Init::Load && i < rows) ? load_n(crow[i] + j * kW, n) : start;
    }
  }
  const A* at[MR];
#pragma GCC unroll 12
  for (int i = 0; i < MR; ++i) at[i] = arow[i];
  for (int p = 0; p < count; ++p) {
    const std::int32_t off = a_off[p];
    const std::uint32_t* bp = kRowTable ? b + b_rows[p] : b + std::ptrdiff_t(p) * kW;
    __m512bh bv[NV];
#pragma GCC unroll 4
    for (int j = 0; j < NV - 1; ++j) bv[j] = (__m512bh)_mm512_loadu_si512(bp + j * b_vec);
    bv[NV - 1] = (__m512bh)(!kRowTable || full
                                ? _mm512_loadu_si512(bp + (NV - 1) * b_vec)
                                : _mm512_maskz_loadu_epi32(tail, bp + (NV - 1) * b_vec));
#pragma GCC unroll 12
    for (int i = 0; i < MR; ++i) {
      const __m512bh ai = (__m512bh)_mm512_set1_epi32(int(load32(at[i] + off)));
#pragma GCC unroll 4
      for (int j = 0; j < NV; ++j) acc[i][j] = _mm512_dpbf16_ps(acc[i][j], ai, bv[j]);
    }
  }
  for (int i = 0; i < rows; ++i) {
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) {
      const __m512 v = relu ? _mm512_max_ps(acc[i][j], _mm512_setzero_ps()) : acc[i][j];
      _mm512_mask_storeu_ps(crow[i] + j * kW, lanes_mask(cols - j * kW), v);
    }
  }
}

// ---- the direct convolution ---------------------------------------------------------------------
template <int NV>
void direct_strip(const detail::DirectConvBf16& d, const std::uint32_t* b, std::ptrdiff_t b_vec,
                  const float* bias, const std::uint16_t* input, float* output, int p_begin,
                  int p_end, int o, int cols, int p0, int pcb, Init init, bool relu) {
  const std::uint16_t* arow[kMR];
  float* crow[kMR];
  for (int q0 = p_begin; q0 < p_end; q0 += kMR) {
    const int rows = imin(kMR, p_end - q0);
    for (int i = 0; i < kMR; ++i) {
      const int q = q0 + imin(i, rows - 1);  // past the end: repeat the last row, unused
      arow[i] = input + d.p_in[q];
      crow[i] = output + d.p_out[q] + o;
    }
    tile<kMR, NV, std::uint16_t, false>(pcb, d.pair_offset + p0, arow, b, b_vec, nullptr, crow,
                                        rows, cols, init, bias + o, relu);
  }
}

void conv_direct(const detail::DirectConvBf16& d, const std::uint32_t* packed, const float* bias,
                 const std::uint16_t* input, float* output, int p_begin, int p_end, int o_begin,
                 int o_end, bool relu) {
  constexpr int kCols = kNV * kW;
  const int strips = ceil_div(d.out_channels, kW), blocks = ceil_div(d.pairs, kPairBlock);
  for (int kb = 0; kb < blocks; ++kb) {
    const int p0 = kb * kPairBlock, pcb = imin(kPairBlock, d.pairs - p0);
    const std::uint32_t* block = packed + std::ptrdiff_t(p0) * strips * kW;
    const Init init = kb == 0 ? Init::Bias : Init::Load;
    const bool last = kb + 1 == blocks;
    for (int o = o_begin; o < o_end; o += kCols) {
      const int cols = imin(kCols, o_end - o), nv = ceil_div(cols, kW);
      const std::uint32_t* b = block + std::ptrdiff_t(o / kW) * pcb * kW;
      const std::ptrdiff_t b_vec = std::ptrdiff_t(pcb) * kW;
      const bool r = relu && last;
      if (nv == 4) {
        direct_strip<4>(d, b, b_vec, bias, input, output, p_begin, p_end, o, cols, p0, pcb, init, r);
      } else if (nv == 3) {
        direct_strip<3>(d, b, b_vec, bias, input, output, p_begin, p_end, o, cols, p0, pcb, init, r);
      } else if (nv == 2) {
        direct_strip<2>(d, b, b_vec, bias, input, output, p_begin, p_end, o, cols, p0, pcb, init, r);
      } else {
        direct_strip<1>(d, b, b_vec, bias, input, output, p_begin, p_end, o, cols, p0, pcb, init, r);
      }
    }
  }
}

// ---- the weight gradient ------------------------------------------------------------------------
template <int NV>
void gradient_block(const detail::WeightGradientBf16& d, const std::uint32_t* x,
                    const std::uint32_t* dy, float* dw, int ld, int k_begin, int k_end, int o,
                    int cols, int j0, int jc) {
  constexpr int MR = kGradRows[NV];
  const std::uint32_t* arow[MR];
  float* crow[MR];
  for (int k0 = k_begin; k0 < k_end; k0 += MR) {
    const int rows = imin(MR, k_end - k0);
    for (int i = 0; i < MR; ++i) {
      const int k = k0 + imin(i, rows - 1);
      arow[i] = x + d.k_offset[k];
      crow[i] = dw + std::ptrdiff_t(k) * ld + o;
    }
    tile<MR, NV, std::uint32_t, true>(jc, d.pair_in + j0, arow, dy + o, kW, d.pair_dy + j0, crow,
                                      rows, cols, Init::Load, nullptr, false);
  }
}

void conv_weight_gradient(const detail::WeightGradientBf16& d, const std::uint32_t* x_pairs,
                          const std::uint32_t* dy_pairs, float* dw, int ld, int k_begin,
                          int k_end) {
  constexpr int kCols = kNV * kW;
  for (int j0 = 0; j0 < d.pairs; j0 += kGradPairs) {
    const int jc = imin(kGradPairs, d.pairs - j0);
    for (int o = 0; o < d.out_channels; o += kCols) {
      const int cols = imin(kCols, d.out_channels - o), nv = ceil_div(cols, kW);
      if (nv == 4) {
        gradient_block<4>(d, x_pairs, dy_pairs, dw, ld, k_begin, k_end, o, cols, j0, jc);
      } else if (nv == 3) {
        gradient_block<3>(d, x_pairs, dy_pairs, dw, ld, k_begin, k_end, o, cols, j0, jc);
      } else if (nv == 2) {
        gradient_block<2>(d, x_pairs, dy_pairs, dw, ld, k_begin, k_end, o, cols, j0, jc);
      } else {
        gradient_block<1>(d, x_pairs, dy_pairs, dw, ld, k_begin, k_end, o, cols, j0, jc);
      }
    }
  }
}

}  // namespace
}  // namespace seegrasp::nn::isa_avx512_bf16

namespace seegrasp::nn::detail {
void add_avx512_bf16_conv_kernels(KernelTable& table) {
  table.to_bf16 = isa_avx512_bf16::to_bf16;
  table.pair_bf16 = isa_avx512_bf16::pair_bf16;
  table.interleave_bf16 = isa_avx512_bf16::interleave_bf16;
  table.conv_bf16_pairs = isa_avx512_bf16::pairs_of;
  table.conv_bf16_weights_words = isa_avx512_bf16::weights_words;
  table.conv_pack_weights_bf16 = isa_avx512_bf16::pack_weights;
  table.conv_direct_bf16 = isa_avx512_bf16::conv_direct;
  table.conv_weight_gradient_bf16 = isa_avx512_bf16::conv_weight_gradient;
}
}  // namespace seegrasp::nn::detail
