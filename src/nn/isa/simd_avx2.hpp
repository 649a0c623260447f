#pragma once
// 8-float vectors on AVX2 + FMA. Included only by kernels_avx2.cpp, compiled with -mavx2 -mfma.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace seegrasp::nn::SEEGRASP_ISA {

inline constexpr int kW = 8;
using vf = __m256;
using vi = __m256i;

// Lane mask with the first n (0..8) lanes set, for maskload / maskstore.
inline __m256i first_n(int n) {
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), lanes);
}

inline vf vzero() { return _mm256_setzero_ps(); }
inline vf vset1(float x) { return _mm256_set1_ps(x); }
inline vf vload(const float* p) { return _mm256_loadu_ps(p); }
inline void vstore(float* p, vf v) { _mm256_storeu_ps(p, v); }
inline vf vload_n(const float* p, int n) { return _mm256_maskload_ps(p, first_n(n)); }
inline void vstore_n(float* p, vf v, int n) { _mm256_maskstore_ps(p, first_n(n), v); }
inline vf vadd(vf a, vf b) { return _mm256_add_ps(a, b); }
inline vf vsub(vf a, vf b) { return _mm256_sub_ps(a, b); }
inline vf vmul(vf a, vf b) { return _mm256_mul_ps(a, b); }
inline vf vdiv(vf a, vf b) { return _mm256_div_ps(a, b); }
inline vf vsqrt(vf a) { return _mm256_sqrt_ps(a); }
inline vf vfma(vf a, vf b, vf c) { return _mm256_fmadd_ps(a, b, c); }
inline vf vmax(vf a, vf b) { return _mm256_max_ps(a, b); }
// r where x is a number, x (NaN) where it is not.
inline vf vblend_nan(vf r, vf x) { return _mm256_blendv_ps(r, x, _mm256_cmp_ps(x, x, _CMP_UNORD_Q)); }
inline float vsum(vf v) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_movehdup_ps(t)));
}

// dst[c * ds + r] = src[r * ss + c] for r, c < kW: an 8 x 8 transpose in registers.
inline void vtranspose(const float* src, std::ptrdiff_t ss, float* dst, std::ptrdiff_t ds) {
  __m256 r[8], a[8], b[8];
  for (int i = 0; i < 8; ++i) r[i] = _mm256_loadu_ps(src + i * ss);
  for (int i = 0; i < 4; ++i) {
    a[2 * i] = _mm256_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    a[2 * i + 1] = _mm256_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
  for (int i = 0; i < 2; ++i) {
    b[4 * i] = _mm256_shuffle_ps(a[4 * i], a[4 * i + 2], 0x44);
    b[4 * i + 1] = _mm256_shuffle_ps(a[4 * i], a[4 * i + 2], 0xee);
    b[4 * i + 2] = _mm256_shuffle_ps(a[4 * i + 1], a[4 * i + 3], 0x44);
    b[4 * i + 3] = _mm256_shuffle_ps(a[4 * i + 1], a[4 * i + 3], 0xee);
  }
  for (int c = 0; c < 4; ++c) {
    _mm256_storeu_ps(dst + c * ds, _mm256_permute2f128_ps(b[c], b[4 + c], 0x20));
    _mm256_storeu_ps(dst + (4 + c) * ds, _mm256_permute2f128_ps(b[c], b[4 + c], 0x31));
  }
}

inline vi vload_index(const std::int32_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}
inline vf vgather(const float* base, vi index) { return _mm256_i32gather_ps(base, index, 4); }
inline vf vgather_n(const float* base, vi index, int n) {
  return _mm256_mask_i32gather_ps(_mm256_setzero_ps(), base, index,
                                  _mm256_castsi256_ps(first_n(n)), 4);
}
// AVX2 has no scatter.
inline void vscatter_n(float* base, vi index, vf v, int n) {
  alignas(32) float values[8];
  alignas(32) std::int32_t where[8];
  _mm256_store_ps(values, v);
  _mm256_store_si256(reinterpret_cast<__m256i*>(where), index);
  for (int i = 0; i < n; ++i) base[where[i]] = values[i];
}

// Lane masks (all-ones lanes), for compares and selects.
using vm = __m256;
inline vm vgt(vf a, vf b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
inline vm visnan(vf a) { return _mm256_cmp_ps(a, a, _CMP_UNORD_Q); }
inline vm vor_mask(vm a, vm b) { return _mm256_or_ps(a, b); }
inline vf vselect(vm m, vf x, vf y) { return _mm256_blendv_ps(y, x, m); }  // m ? x : y
inline vi vselect_index(vm m, vi x, vi y) {
  return _mm256_castps_si256(
      _mm256_blendv_ps(_mm256_castsi256_ps(y), _mm256_castsi256_ps(x), m));
}
inline vi vset1_index(std::int32_t x) { return _mm256_set1_epi32(x); }
inline vi vadd_index(vi a, vi b) { return _mm256_add_epi32(a, b); }
inline void vstore_index_n(std::int32_t* p, vi v, int n) {
  _mm256_maskstore_epi32(p, first_n(n), v);
}

inline vf vload_bf16(const std::uint16_t* p) {
  const __m128i raw = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  return _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_cvtepu16_epi32(raw), 16));
}
inline vf vload_bf16_n(const std::uint16_t* p, int n) {
  alignas(16) std::uint16_t part[8] = {};
  for (int i = 0; i < n; ++i) part[i] = p[i];
  return vload_bf16(part);
}
inline vf vload_s8(const std::int8_t* p) {
  const __m128i raw = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
  return _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(raw));
}
inline vf vload_s8_n(const std::int8_t* p, int n) {
  alignas(16) std::int8_t part[16] = {};
  for (int i = 0; i < n; ++i) part[i] = p[i];
  return vload_s8(part);
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
