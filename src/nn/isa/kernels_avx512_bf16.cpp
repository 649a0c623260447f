// The bfloat16 products of mixed-precision training, for CPUs with AVX-512 BF16 (Cooper Lake,
// Sapphire Rapids, Zen 4 and later). This file alone is compiled with -mavx512bf16 on top of the
// AVX-512 flags (src/nn/CMakeLists.txt); kernels_avx512.cpp adds its functions to the AVX-512
// table only when CPUID reports BF16.
//
// The GEMM has layers::gemm's contract (row-major float32 operands and result) and its blocking:
// op(A) and op(B) are rounded to bfloat16 (round to nearest even, by vcvtne2ps2bf16: NaN stays
// NaN, float32 subnormals become zero) while they are packed, as pairs of consecutive k, and each
// vdpbf16ps adds two exact products per lane to float32 sums. Every element of C is a sum over k
// pairs in increasing order in one lane, whatever the tile, block or caller's split it falls in,
// and every operand goes through the same conversion instruction (masked loads at edges), so
// results do not depend on how callers cut the work.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "../kernel_table.hpp"
#include "simd_avx512_bf16.hpp"

namespace seegrasp::nn::isa_avx512_bf16 {
namespace {

// Register tile 8 rows x 3 vectors (24 float32 accumulators); k blocks of 256 values (128 pairs:
// a 48-column panel of B is 24 KB, in L1 beside A's 4 KB panel), 128 rows of A per block.
constexpr int kMR = 8, kNV = 3, kNR = kNV * kW;
constexpr int kKC = 256, kMC = 128, kNC = 2016;
static_assert(kKC % 2 == 0 && kMC % (2 * kMR) == 0 && kNC % kNR == 0, "blocks hold whole tiles");

inline int round_up(int a, int b) { return (a + b - 1) / b * b; }

// 32 consecutive floats (n of them valid, the rest 0) as 16 pairs in their own order.
inline __m512i consecutive_pairs(const float* p, int n, __m512 scale) {
  const __m512 lo = _mm512_mul_ps(load_n(p, n), scale);
  const __m512 hi = _mm512_mul_ps(load_n(p + kW, n - kW), scale);
  return (__m512i)_mm512_cvtne2ps_pbh(hi, lo);
}

// dst[c * ds + r] = src[r * 16 + c] for 16 x 16 32-bit words: the float register transpose
// (its shuffles move bits, they convert nothing).
inline void transpose16(const std::uint32_t* src, std::uint32_t* dst, std::ptrdiff_t ds) {
  vtranspose(reinterpret_cast<const float*>(src), 16, reinterpret_cast<float*>(dst), ds);
}

// ---- packing: panels of k pairs --------------------------------------------------------------
// A panel: [pairs][kMR] words, word = (op(A)[i][2p], op(A)[i][2p + 1]) x alpha as bf16. B panel:
// [pairs][kNR] words likewise. Rows or columns past the matrix and the second half of an odd
// last pair are zeros.

// op(A) rows [ic, ic + mcb), k [pc, pc + kcb).
void pack_a(bool trans, const float* a, int lda, int ic, int mcb, int pc, int kcb, float alpha,
            std::uint32_t* dst) {
  const int pairs = (kcb + 1) / 2;
  const __m512 scale = _mm512_set1_ps(alpha);
  alignas(64) std::uint32_t block[16 * 16], turned[16 * 16];
  for (int i0 = 0; i0 < mcb; i0 += 2 * kMR) {
    const int rows = imin(2 * kMR, mcb - i0);
    std::uint32_t* panel0 = dst + std::ptrdiff_t(i0 / kMR) * pairs * kMR;
    std::uint32_t* panel1 = panel0 + std::ptrdiff_t(pairs) * kMR;  // only if rows > kMR
    for (int p0 = 0; p0 < pairs; p0 += 16) {
      const int count = imin(16, pairs - p0), k0 = pc + 2 * p0, kn = imin(32, kcb - 2 * p0);
      if (trans) {
        // A is k x m: rows 2p, 2p + 1 of A hold the pair for 16 consecutive i.
        for (int q = 0; q < count; ++q) {
          const float* r0 = a + std::ptrdiff_t(k0 + 2 * q) * lda + ic + i0;
          const __m512 lo = _mm512_mul_ps(load_n(r0, rows), scale);
          const __m512 hi = 2 * q + 1 < kn ? _mm512_mul_ps(load_n(r0 + lda, rows), scale)
                                           : _mm512_setzero_ps();
          _mm512_storeu_si512(turned + q * 16, interleave_pairs(lo, hi));
        }
      } else {
        // A is m x k: row i's k are consecutive, so its pairs come out in order; turn 16 x 16.
        for (int r = 0; r < 16; ++r) {
          const __m512i v =
              r < rows ? consecutive_pairs(a + std::ptrdiff_t(ic + i0 + r) * lda + k0, kn, scale)
                       : _mm512_setzero_si512();
          _mm512_storeu_si512(block + r * 16, v);
        }
        transpose16(block, turned, 16);
      }
      for (int q = 0; q < count; ++q) {
        std::memcpy(panel0 + std::ptrdiff_t(p0 + q) * kMR, turned + q * 16, 4 * kMR);
        if (rows > kMR) {
          std::memcpy(panel1 + std::ptrdiff_t(p0 + q) * kMR, turned + q * 16 + kMR, 4 * kMR);
        }
      }
    }
  }
}

// op(B) k [pc, pc + kcb), columns [jc, jc + ncb).
void pack_b(bool trans, const float* b, int ldb, int pc, int kcb, int jc, int ncb,
            std::uint32_t* dst) {
  const int pairs = (kcb + 1) / 2;
  const __m512 one = _mm512_set1_ps(1.0f);
  alignas(64) std::uint32_t block[16 * 16], turned[16 * 16];
  for (int j0 = 0; j0 < ncb; j0 += kNR) {
    std::uint32_t* panel = dst + std::ptrdiff_t(j0 / kNR) * pairs * kNR;
    for (int c = 0; c < kNR; c += kW) {
      const int cols = imax(0, imin(kW, ncb - j0 - c));
      const int j = jc + j0 + c;
      if (!trans) {
        // B is k x n: rows 2p and 2p + 1 side by side.
        for (int p = 0; p < pairs; ++p) {
          const float* r0 = b + std::ptrdiff_t(pc + 2 * p) * ldb + j;
          const __m512 hi = 2 * p + 1 < kcb ? load_n(r0 + ldb, cols) : _mm512_setzero_ps();
          _mm512_storeu_si512(panel + std::ptrdiff_t(p) * kNR + c,
                              interleave_pairs(load_n(r0, cols), hi));
        }
        continue;
      }
      // B is n x k: column j's k are consecutive; 16 columns x 16 pairs, turned.
      for (int p0 = 0; p0 < pairs; p0 += 16) {
        const int count = imin(16, pairs - p0), kn = imin(32, kcb - 2 * p0);
        for (int r = 0; r < 16; ++r) {
          const __m512i v =
              r < cols ? consecutive_pairs(b + std::ptrdiff_t(j + r) * ldb + pc + 2 * p0, kn, one)
                       : _mm512_setzero_si512();
          _mm512_storeu_si512(block + r * 16, v);
        }
        transpose16(block, turned, 16);
        for (int q = 0; q < count; ++q) {
          std::memcpy(panel + std::ptrdiff_t(p0 + q) * kNR + c, turned + q * 16, 4 * kW);
        }
      }
    }
  }
}

// ---- the register tile -----------------------------------------------------------------------
// C[rows x cols] += sum over `pairs` of A panel x B panel; NV vectors of columns.
template <int NV>
inline void tile(int pairs, const std::uint32_t* a, const std::uint32_t* b, float* c,
                 std::ptrdiff_t ldc, int rows, int cols) {
  __m512 acc[kMR][NV];
  const bool full = rows == kMR && cols == NV * kW;
#pragma GCC unroll 8
  for (int i = 0; i < kMR; ++i) {
#pragma GCC unroll 3
    for (int j = 0; j < NV; ++j) {
      acc[i][j] = i >= rows ? _mm512_setzero_ps()
                  : full    ? _mm512_loadu_ps(c + i * ldc + j * kW)
                            : load_n(c + i * ldc + j * kW, cols - j * kW);
    }
  }
  for (int p = 0; p < pairs; ++p) {
    __m512bh bv[NV];
#pragma GCC unroll 3
    for (int j = 0; j < NV; ++j) {
      bv[j] = (__m512bh)_mm512_loadu_si512(b + std::ptrdiff_t(p) * kNR + j * kW);
    }
    const std::uint32_t* ap = a + std::ptrdiff_t(p) * kMR;
#pragma GCC unroll 8
    for (int i = 0; i < kMR; ++i) {
      const __m512bh ai = (__m512bh)_mm512_set1_epi32(int(ap[i]));
#pragma GCC unroll 3
      for (int j = 0; j < NV; ++j) acc[i][j] = _mm512_dpbf16_ps(acc[i][j], ai, bv[j]);
    }
  }
  for (int i = 0; i < rows; ++i) {
#pragma GCC unroll 3
    for (int j = 0; j < NV; ++j) {
      if (full) {
        _mm512_storeu_ps(c + i * ldc + j * kW, acc[i][j]);
      } else {
        _mm512_mask_storeu_ps(c + i * ldc + j * kW, lanes_mask(cols - j * kW), acc[i][j]);
      }
    }
  }
}

// tile<nv> for nv in [1, kNV]: a narrow right edge multiplies only the vectors it has.
inline void tile_nv(int nv, int pairs, const std::uint32_t* a, const std::uint32_t* b, float* c,
                    std::ptrdiff_t ldc, int rows, int cols) {
  if (nv >= 3) {
    tile<3>(pairs, a, b, c, ldc, rows, cols);
  } else if (nv == 2) {
    tile<2>(pairs, a, b, c, ldc, rows, cols);
  } else {
    tile<1>(pairs, a, b, c, ldc, rows, cols);
  }
}

// ---- the GEMM ----------------------------------------------------------------------------------
std::size_t gemm_workspace(int m, int n, int k) {
  if (m <= 0 || n <= 0 || k <= 0) return 0;
  const std::size_t pairs = std::size_t(imin(k, kKC) + 1) / 2;
  return pairs * std::size_t(round_up(imin(m, kMC), 2 * kMR)) +
         pairs * std::size_t(round_up(imin(n, kNC), kNR));
}

void scale_c(int m, int n, float beta, float* c, int ldc) {
  for (int i = 0; i < m; ++i) {
    float* row = c + std::ptrdiff_t(i) * ldc;
    if (beta == 0.0f) {
      std::memset(row, 0, sizeof(float) * n);
    } else {
      for (int j = 0; j < n; ++j) row[j] *= beta;
    }
  }
}

void gemm(bool trans_a, bool trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc, float* workspace) {
  if (m <= 0 || n <= 0) return;
  if (beta != 1.0f) scale_c(m, n, beta, c, ldc);
  if (k <= 0 || alpha == 0.0f) return;
  const int max_pairs = (imin(k, kKC) + 1) / 2;
  auto* packed_a = reinterpret_cast<std::uint32_t*>(workspace);
  std::uint32_t* packed_b = packed_a + std::ptrdiff_t(max_pairs) * round_up(imin(m, kMC), 2 * kMR);
  for (int jc = 0; jc < n; jc += kNC) {
    const int ncb = imin(kNC, n - jc);
    for (int pc = 0; pc < k; pc += kKC) {
      const int kcb = imin(kKC, k - pc), pairs = (kcb + 1) / 2;
      pack_b(trans_b, b, ldb, pc, kcb, jc, ncb, packed_b);
      for (int ic = 0; ic < m; ic += kMC) {
        const int mcb = imin(kMC, m - ic);
        pack_a(trans_a, a, lda, ic, mcb, pc, kcb, alpha, packed_a);
        for (int j0 = 0; j0 < ncb; j0 += kNR) {
          const int cols = imin(kNR, ncb - j0);
          const std::uint32_t* bp = packed_b + std::ptrdiff_t(j0 / kNR) * pairs * kNR;
          for (int i0 = 0; i0 < mcb; i0 += kMR) {
            const std::uint32_t* ap = packed_a + std::ptrdiff_t(i0 / kMR) * pairs * kMR;
            tile_nv((cols + kW - 1) / kW, pairs, ap, bp,
                    c + std::ptrdiff_t(ic + i0) * ldc + jc + j0, ldc, imin(kMR, mcb - i0), cols);
          }
        }
      }
    }
  }
}

// ---- the peak loop -----------------------------------------------------------------------------
// 24 independent dot-product chains, as the GEMM tile keeps (measure_peak_flops).
constexpr int kPeakChains = kMR * kNV;

float bf16_peak(long iterations) {
  __m512 acc[kPeakChains];
  const __m512bh x = (__m512bh)_mm512_set1_epi32(0x3f7f3f7f);  // ~0.996
  const __m512bh y = (__m512bh)_mm512_set1_epi32(0x33803380);  // ~6e-8
#pragma GCC unroll 32
  for (int i = 0; i < kPeakChains; ++i) acc[i] = _mm512_set1_ps(float(i));
  for (long r = 0; r < iterations; ++r) {
#pragma GCC unroll 32
    for (int i = 0; i < kPeakChains; ++i) acc[i] = _mm512_dpbf16_ps(acc[i], x, y);
  }
  __m512 sum = acc[0];
  for (int i = 1; i < kPeakChains; ++i) sum = _mm512_add_ps(sum, acc[i]);
  return _mm512_reduce_add_ps(sum);
}

}  // namespace
}  // namespace seegrasp::nn::isa_avx512_bf16

namespace seegrasp::nn::detail {
void add_avx512_bf16_kernels(KernelTable& table) {
  table.gemm_bf16_workspace = isa_avx512_bf16::gemm_workspace;
  table.gemm_bf16 = isa_avx512_bf16::gemm;
  table.bf16_peak = isa_avx512_bf16::bf16_peak;
}
}  // namespace seegrasp::nn::detail
