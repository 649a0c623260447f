// The kernels for CPUs with AVX2 and FMA (Haswell and later, Zen 1 and later). This file alone is
// compiled with -mavx2 -mfma (src/nn/CMakeLists.txt).
#define SEEGRASP_ISA isa_avx2
#include "simd_avx2.hpp"

namespace seegrasp::nn::isa_avx2 {
// 6 rows x 2 vectors = 12 accumulators of the 16 registers.
inline constexpr int kMR = 6, kNV = 2, kKC = 256, kMC = 120, kNC = 2048;
inline constexpr int kConvMR = 6, kConvNV = 2, kConvKC = 128;
// The weight gradient's tile rows per width in vectors (more rows where the channels are few),
// and its positions per pass (the dy rows of a pass stay in L1/L2).
inline constexpr int kWgradRows[] = {0, 12, 6};
inline constexpr int kWgradPositions = 128;
inline constexpr int kWinoMR = 6, kWinoNV = 2;
}  // namespace seegrasp::nn::isa_avx2

#include "kernels_impl.hpp"

namespace seegrasp::nn::detail {
const KernelTable& avx2_kernels() {
  static const KernelTable table = isa_avx2::make_table(KernelIsa::Avx2);
  return table;
}
}  // namespace seegrasp::nn::detail
