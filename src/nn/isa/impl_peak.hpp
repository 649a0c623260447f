// The multiply-add peak loop that measure_peak_flops() times: the figure the training profile's
// GFLOP/s are compared with.
// A part of kernels_impl.hpp (see there), which includes it once per instruction set after the
// vector vocabulary (simd_*.hpp), its blocking constants and the earlier parts.

namespace seegrasp::nn::SEEGRASP_ISA {

// As many independent multiply-add chains as the GEMM tile has accumulators (what the register
// file holds, enough to hide the FMA latency on every pipe); `iterations` rounds of one
// multiply-add per chain. The result depends on every chain, so the compiler keeps them all.
inline constexpr int kPeakChains = kMR * kNV;

float fma_peak(long iterations) {
  vf acc[kPeakChains];
  const vf scale = vset1(0.999f), shift = vset1(1e-7f);
#pragma GCC unroll 32
  for (int i = 0; i < kPeakChains; ++i) acc[i] = vset1(float(i));
  for (long r = 0; r < iterations; ++r) {
#pragma GCC unroll 32
    for (int i = 0; i < kPeakChains; ++i) acc[i] = vfma(acc[i], scale, shift);
  }
  vf sum = acc[0];
  for (int i = 1; i < kPeakChains; ++i) sum = vadd(sum, acc[i]);
  return vsum(sum);
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
