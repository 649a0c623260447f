// The kernels for CPUs with AVX-512 F/BW/VL/DQ (Skylake-SP and later, Zen 4 and later). This file
// alone is compiled with those instruction sets enabled (src/nn/CMakeLists.txt).
#define SEEGRASP_ISA isa_avx512
#include "simd_avx512.hpp"

namespace seegrasp::nn::isa_avx512 {
// 8 rows x 3 vectors = 24 accumulators of the 32 registers; blocks sized for a 1 MB L2.
inline constexpr int kMR = 8, kNV = 3, kKC = 256, kMC = 128, kNC = 2016;
// Convolutions: 6 positions x 4 vectors (64 output channels: conv 1 in one tile), a k block of
// the packed weights (128 x 64 floats) staying in the 48 KB L1.
inline constexpr int kConvMR = 6, kConvNV = 4, kConvKC = 128;
// The weight gradient's tile rows per width in vectors (more rows where the channels are few),
// and its positions per pass (the dy rows of a pass stay in L1/L2).
inline constexpr int kWgradRows[] = {0, 12, 12, 8, 6};
inline constexpr int kWgradPositions = 128;
// Winograd: 8 tiles x 2 vectors (13 x 13 maps have 16 tiles of 4 x 4).
inline constexpr int kWinoMR = 8, kWinoNV = 2;
}  // namespace seegrasp::nn::isa_avx512

#include "kernels_impl.hpp"

namespace seegrasp::nn::detail {
void add_avx512_bf16_kernels(KernelTable& table);       // kernels_avx512_bf16.cpp
void add_avx512_bf16_conv_kernels(KernelTable& table);  // conv_avx512_bf16.cpp

const KernelTable& avx512_kernels() {
  static const KernelTable table = [] {
    KernelTable t = isa_avx512::make_table(KernelIsa::Avx512);
    if (cpu_features().avx512_bf16) {
      add_avx512_bf16_kernels(t);
      add_avx512_bf16_conv_kernels(t);
    }
    return t;
  }();
  return table;
}
}  // namespace seegrasp::nn::detail
