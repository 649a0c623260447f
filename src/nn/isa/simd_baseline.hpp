#pragma once
// 4-float vectors in portable GCC/Clang vector extensions: SSE2 on any x86-64 (no FMA: vfma is a
// multiply then an add), whatever the target offers elsewhere. Included only by
// kernels_baseline.cpp, compiled with no instruction-set flags.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "seegrasp/nn/half.hpp"

namespace seegrasp::nn::SEEGRASP_ISA {

inline constexpr int kW = 4;
typedef float vf __attribute__((vector_size(16)));
typedef std::int32_t vi __attribute__((vector_size(16)));
// The same types for loads and stores at any float alignment, allowed to alias floats.
typedef float vf_unaligned __attribute__((vector_size(16), aligned(4), may_alias));
typedef std::int32_t vi_unaligned __attribute__((vector_size(16), aligned(4), may_alias));

inline vf vzero() { return vf{0.0f, 0.0f, 0.0f, 0.0f}; }
inline vf vset1(float x) { return vf{x, x, x, x}; }
inline vf vload(const float* p) { return *reinterpret_cast<const vf_unaligned*>(p); }
inline void vstore(float* p, vf v) { *reinterpret_cast<vf_unaligned*>(p) = v; }
// n <= kW. GCC 12 turns these loops into memcpy and then warns (falsely) that the copy may
// run past v.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Warray-bounds"
#pragma GCC diagnostic ignored "-Wstringop-overread"
#endif
inline vf vload_n(const float* p, int n) {
  vf v = vzero();
  for (int i = 0; i < n; ++i) v[i] = p[i];
  return v;
}
inline void vstore_n(float* p, vf v, int n) {
  for (int i = 0; i < n; ++i) p[i] = v[i];
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
inline vf vadd(vf a, vf b) { return a + b; }
inline vf vsub(vf a, vf b) { return a - b; }
inline vf vmul(vf a, vf b) { return a * b; }
inline vf vdiv(vf a, vf b) { return a / b; }
inline vf vsqrt(vf a) {
  return vf{__builtin_sqrtf(a[0]), __builtin_sqrtf(a[1]), __builtin_sqrtf(a[2]),
            __builtin_sqrtf(a[3])};
}
inline vf vfma(vf a, vf b, vf c) { return a * b + c; }
inline vf vmax(vf a, vf b) {
  vf r;
  for (int i = 0; i < kW; ++i) r[i] = a[i] > b[i] ? a[i] : b[i];
  return r;
}
// r where x is a number, x (NaN) where it is not.
inline vf vblend_nan(vf r, vf x) {
  for (int i = 0; i < kW; ++i) {
    if (x[i] != x[i]) r[i] = x[i];
  }
  return r;
}
inline float vsum(vf v) { return (v[0] + v[2]) + (v[1] + v[3]); }

// dst[c * ds + r] = src[r * ss + c] for r, c < kW.
inline void vtranspose(const float* src, std::ptrdiff_t ss, float* dst, std::ptrdiff_t ds) {
  for (int r = 0; r < kW; ++r) {
    for (int c = 0; c < kW; ++c) dst[c * ds + r] = src[r * ss + c];
  }
}

inline vi vload_index(const std::int32_t* p) { return *reinterpret_cast<const vi_unaligned*>(p); }
inline vf vgather(const float* base, vi index) {
  return vf{base[index[0]], base[index[1]], base[index[2]], base[index[3]]};
}
inline vf vgather_n(const float* base, vi index, int n) {
  vf v = vzero();
  for (int i = 0; i < n; ++i) v[i] = base[index[i]];
  return v;
}
inline void vscatter_n(float* base, vi index, vf v, int n) {
  for (int i = 0; i < n; ++i) base[index[i]] = v[i];
}

// Lane masks (-1 / 0 per lane), for compares and selects.
using vm = vi;
inline vm vgt(vf a, vf b) {
  vm m;
  for (int i = 0; i < kW; ++i) m[i] = a[i] > b[i] ? -1 : 0;
  return m;
}
inline vm visnan(vf a) {
  vm m;
  for (int i = 0; i < kW; ++i) m[i] = a[i] != a[i] ? -1 : 0;
  return m;
}
inline vm vor_mask(vm a, vm b) { return a | b; }
inline vf vselect(vm m, vf x, vf y) {
  for (int i = 0; i < kW; ++i) y[i] = m[i] ? x[i] : y[i];
  return y;
}
inline vi vselect_index(vm m, vi x, vi y) {
  for (int i = 0; i < kW; ++i) y[i] = m[i] ? x[i] : y[i];
  return y;
}
inline vi vset1_index(std::int32_t x) { return vi{x, x, x, x}; }
inline vi vadd_index(vi a, vi b) { return a + b; }
inline void vstore_index_n(std::int32_t* p, vi v, int n) {
  for (int i = 0; i < n && i < kW; ++i) p[i] = v[i];
}

inline vf vload_bf16(const std::uint16_t* p) {
  return vf{bf16_to_f32(p[0]), bf16_to_f32(p[1]), bf16_to_f32(p[2]), bf16_to_f32(p[3])};
}
inline vf vload_bf16_n(const std::uint16_t* p, int n) {
  vf v = vzero();
  for (int i = 0; i < n; ++i) v[i] = bf16_to_f32(p[i]);
  return v;
}
inline vf vload_s8(const std::int8_t* p) {
  return vf{float(p[0]), float(p[1]), float(p[2]), float(p[3])};
}
inline vf vload_s8_n(const std::int8_t* p, int n) {
  vf v = vzero();
  for (int i = 0; i < n; ++i) v[i] = float(p[i]);
  return v;
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
