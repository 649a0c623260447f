// The kernels for any CPU of the target architecture (on x86-64: SSE2), compiled with no
// instruction-set flags: the fallback when the CPU has neither AVX2 nor AVX-512.
#define SEEGRASP_ISA isa_baseline
#include "simd_baseline.hpp"

namespace seegrasp::nn::isa_baseline {
// 4 rows x 2 vectors = 8 accumulators (of 16 SSE registers, leaving room for products: no FMA).
inline constexpr int kMR = 4, kNV = 2, kKC = 256, kMC = 128, kNC = 2048;
inline constexpr int kConvMR = 4, kConvNV = 2, kConvKC = 128;
// The weight gradient's tile rows per width in vectors (more rows where the channels are few),
// and its positions per pass (the dy rows of a pass stay in L1/L2).
inline constexpr int kWgradRows[] = {0, 8, 4};
inline constexpr int kWgradPositions = 128;
inline constexpr int kWinoMR = 4, kWinoNV = 2;
}  // namespace seegrasp::nn::isa_baseline

#include "kernels_impl.hpp"

namespace seegrasp::nn::detail {
const KernelTable& baseline_kernels() {
  static const KernelTable table = isa_baseline::make_table(KernelIsa::Baseline);
  return table;
}
}  // namespace seegrasp::nn::detail
