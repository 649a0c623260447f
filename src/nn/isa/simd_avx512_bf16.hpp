#pragma once
// The small vocabulary both bf16 files share (kernels_avx512_bf16.cpp: the GEMM;
// conv_avx512_bf16.cpp: the convolutions), compiled with AVX-512 BF16 enabled. Internal to the nn
// module; namespace isa_avx512_bf16, apart from every other copy's.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

// The float vocabulary (kW, vtranspose, ...) in this namespace first.
#define SEEGRASP_ISA isa_avx512_bf16
#include "simd_avx512.hpp"

namespace seegrasp::nn::isa_avx512_bf16 {

inline int imin(int a, int b) { return a < b ? a : b; }
inline int imax(int a, int b) { return a > b ? a : b; }
inline int ceil_div(int a, int b) { return (a + b - 1) / b; }
// The first n lanes, for any n (<= 0: none, >= kW: all).
inline __mmask16 lanes_mask(int n) {
  return n >= kW ? __mmask16(0xFFFF) : n <= 0 ? __mmask16(0) : __mmask16((1u << n) - 1u);
}
// The first n floats (the rest 0, never read), for any n.
inline __m512 load_n(const float* p, int n) { return _mm512_maskz_loadu_ps(lanes_mask(n), p); }

// 16 pairs (lo[l], hi[l]) as bf16 (nearest even, float32 subnormals to zero), lo in the low half
// of each 32-bit lane: the layout vdpbf16ps multiplies pairwise.
inline __m512i interleave_pairs(__m512 lo, __m512 hi) {
  alignas(64) static constexpr std::uint16_t kOrder[32] = {
      0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23,
      8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31};
  const __m512i both = (__m512i)_mm512_cvtne2ps_pbh(hi, lo);  // lo's 16, then hi's 16
  return _mm512_permutexvar_epi16(_mm512_load_si512(kOrder), both);
}

}  // namespace seegrasp::nn::isa_avx512_bf16
