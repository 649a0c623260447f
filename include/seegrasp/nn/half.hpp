#pragma once
// 16-bit floats <-> float32, exactly as the safetensors reference and PyTorch convert them:
// bfloat16 (the bf16 head, BF16 tensors) and IEEE half (F16 tensors, read only). One
// implementation for the file format and the kernels.
//
// Threading: pure functions.
#include <bit>
#include <cstdint>

namespace seegrasp::nn {

// Exact: a bfloat16 is a float32's top half.
inline float bf16_to_f32(std::uint16_t bits) {
  return std::bit_cast<float>(static_cast<std::uint32_t>(bits) << 16);
}

// Round to nearest, ties to even; a NaN stays a (quiet) NaN; a finite value beyond bf16's range
// rounds to inf, as IEEE rounding does.
inline std::uint16_t f32_to_bf16(float value) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(value);
  if ((bits & 0x7FFFFFFFu) > 0x7F800000u) {
    // NaN: keep sign and top payload bits, force the quiet bit so truncation cannot make an inf.
    return static_cast<std::uint16_t>((bits >> 16) | 0x0040u);
  }
  // Add 0x7FFF plus the lowest kept bit, then truncate.
  const std::uint32_t rounding = 0x7FFFu + ((bits >> 16) & 1u);
  return static_cast<std::uint16_t>((bits + rounding) >> 16);
}

// Exact (every half is a float32): zero, subnormals, normals, inf and NaN with its payload.
inline float f16_to_f32(std::uint16_t bits) {
  const std::uint32_t sign = static_cast<std::uint32_t>(bits & 0x8000u) << 16;
  const std::uint32_t exponent = (bits >> 10) & 0x1Fu;
  const std::uint32_t mantissa = bits & 0x3FFu;
  if (exponent == 0) {
    // Zero or subnormal: mantissa x 2^-24, exact in float (11 significant bits at most).
    const float magnitude = static_cast<float>(mantissa) * 0x1p-24f;
    return sign ? -magnitude : magnitude;
  }
  std::uint32_t out;
  if (exponent == 0x1F) {
    out = sign | 0x7F800000u | (mantissa << 13);  // inf, or NaN with its payload kept
  } else {
    out = sign | ((exponent + (127 - 15)) << 23) | (mantissa << 13);
  }
  return std::bit_cast<float>(out);
}

}  // namespace seegrasp::nn
