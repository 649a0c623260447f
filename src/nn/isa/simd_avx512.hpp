#pragma once
// 16-float vectors on AVX-512 (F, BW, VL, DQ). Included only by kernels_avx512.cpp, which is
// compiled with those instruction sets enabled; see kernels_impl.hpp for the contract.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace seegrasp::nn::SEEGRASP_ISA {

inline constexpr int kW = 16;  // floats per vector
using vf = __m512;
using vi = __m512i;

inline __mmask16 first_n(int n) { return static_cast<__mmask16>((1u << n) - 1u); }

inline vf vzero() { return _mm512_setzero_ps(); }
inline vf vset1(float x) { return _mm512_set1_ps(x); }
inline vf vload(const float* p) { return _mm512_loadu_ps(p); }
inline void vstore(float* p, vf v) { _mm512_storeu_ps(p, v); }
// The first n (0..kW) lanes; the others read as 0 and are not written.
inline vf vload_n(const float* p, int n) { return _mm512_maskz_loadu_ps(first_n(n), p); }
inline void vstore_n(float* p, vf v, int n) { _mm512_mask_storeu_ps(p, first_n(n), v); }
inline vf vadd(vf a, vf b) { return _mm512_add_ps(a, b); }
inline vf vsub(vf a, vf b) { return _mm512_sub_ps(a, b); }
inline vf vmul(vf a, vf b) { return _mm512_mul_ps(a, b); }
inline vf vdiv(vf a, vf b) { return _mm512_div_ps(a, b); }
inline vf vsqrt(vf a) { return _mm512_sqrt_ps(a); }
inline vf vfma(vf a, vf b, vf c) { return _mm512_fmadd_ps(a, b, c); }  // a * b + c
inline vf vmax(vf a, vf b) { return _mm512_max_ps(a, b); }
// r where x is a number, x (NaN) where it is not.
inline vf vblend_nan(vf r, vf x) {
  return _mm512_mask_mov_ps(r, _mm512_cmp_ps_mask(x, x, _CMP_UNORD_Q), x);
}
inline float vsum(vf v) { return _mm512_reduce_add_ps(v); }

// dst[c * ds + r] = src[r * ss + c] for r, c < kW: a 16 x 16 transpose in registers.
inline void vtranspose(const float* src, std::ptrdiff_t ss, float* dst, std::ptrdiff_t ds) {
  __m512 r[16], a[16], b[16];
  for (int i = 0; i < 16; ++i) r[i] = _mm512_loadu_ps(src + i * ss);
  for (int i = 0; i < 8; ++i) {
    a[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    a[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
  // b[4i + c] holds, in 128-bit lane L, column 4L + c of rows 4i..4i+3.
  for (int i = 0; i < 4; ++i) {
    b[4 * i] = _mm512_shuffle_ps(a[4 * i], a[4 * i + 2], 0x44);
    b[4 * i + 1] = _mm512_shuffle_ps(a[4 * i], a[4 * i + 2], 0xee);
    b[4 * i + 2] = _mm512_shuffle_ps(a[4 * i + 1], a[4 * i + 3], 0x44);
    b[4 * i + 3] = _mm512_shuffle_ps(a[4 * i + 1], a[4 * i + 3], 0xee);
  }
  for (int c = 0; c < 4; ++c) {
    const __m512 c0 = _mm512_shuffle_f32x4(b[c], b[4 + c], 0x88);
    const __m512 c1 = _mm512_shuffle_f32x4(b[c], b[4 + c], 0xdd);
    const __m512 d0 = _mm512_shuffle_f32x4(b[8 + c], b[12 + c], 0x88);
    const __m512 d1 = _mm512_shuffle_f32x4(b[8 + c], b[12 + c], 0xdd);
    _mm512_storeu_ps(dst + c * ds, _mm512_shuffle_f32x4(c0, d0, 0x88));
    _mm512_storeu_ps(dst + (8 + c) * ds, _mm512_shuffle_f32x4(c0, d0, 0xdd));
    _mm512_storeu_ps(dst + (4 + c) * ds, _mm512_shuffle_f32x4(c1, d1, 0x88));
    _mm512_storeu_ps(dst + (12 + c) * ds, _mm512_shuffle_f32x4(c1, d1, 0xdd));
  }
}

// 32-bit lane indices, for gathers.
inline vi vload_index(const std::int32_t* p) {
  return _mm512_loadu_si512(reinterpret_cast<const void*>(p));
}
inline vf vgather(const float* base, vi index) { return _mm512_i32gather_ps(index, base, 4); }
inline vf vgather_n(const float* base, vi index, int n) {
  return _mm512_mask_i32gather_ps(_mm512_setzero_ps(), first_n(n), index, base, 4);
}
inline void vscatter_n(float* base, vi index, vf v, int n) {
  _mm512_mask_i32scatter_ps(base, first_n(n), index, v, 4);
}

// Lane masks, for compares and selects.
using vm = __mmask16;
inline vm vgt(vf a, vf b) { return _mm512_cmp_ps_mask(a, b, _CMP_GT_OQ); }
inline vm visnan(vf a) { return _mm512_cmp_ps_mask(a, a, _CMP_UNORD_Q); }
inline vm vor_mask(vm a, vm b) { return static_cast<vm>(a | b); }
inline vf vselect(vm m, vf x, vf y) { return _mm512_mask_blend_ps(m, y, x); }  // m ? x : y
inline vi vselect_index(vm m, vi x, vi y) { return _mm512_mask_blend_epi32(m, y, x); }
inline vi vset1_index(std::int32_t x) { return _mm512_set1_epi32(x); }
inline vi vadd_index(vi a, vi b) { return _mm512_add_epi32(a, b); }
inline void vstore_index_n(std::int32_t* p, vi v, int n) {
  _mm512_mask_storeu_epi32(p, first_n(n), v);
}

// Weights stored narrower than float32, widened in registers.
inline vf vload_bf16(const std::uint16_t* p) {
  const __m256i raw = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  return _mm512_castsi512_ps(_mm512_slli_epi32(_mm512_cvtepu16_epi32(raw), 16));
}
inline vf vload_bf16_n(const std::uint16_t* p, int n) {
  const __m256i raw = _mm256_maskz_loadu_epi16(first_n(n), p);
  return _mm512_castsi512_ps(_mm512_slli_epi32(_mm512_cvtepu16_epi32(raw), 16));
}
inline vf vload_s8(const std::int8_t* p) {
  const __m128i raw = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  return _mm512_cvtepi32_ps(_mm512_cvtepi8_epi32(raw));
}
inline vf vload_s8_n(const std::int8_t* p, int n) {
  const __m128i raw = _mm_maskz_loadu_epi8(first_n(n), p);
  return _mm512_cvtepi32_ps(_mm512_cvtepi8_epi32(raw));
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
