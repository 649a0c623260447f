#pragma once
// Which vector kernels the network runs on, and what the machine offers. The library is built
// for any x86-64 CPU; its kernels exist in several copies compiled for wider instruction sets
// (AVX2 + FMA, AVX-512, AVX-512 with BF16 dot products), and the widest the CPU supports is
// chosen at run time from CPUID. The environment variable SEEGRASP_KERNELS (baseline | avx2 |
// avx512) forces a narrower copy, for comparisons; it is read once, at the first use.
//
// Results of one copy do not depend on thread counts; copies differ from each other in the last
// bits (FMA contracts a multiply and an add into one rounding, the baseline copy has no FMA).
//
// Threading: every function here may be called from any thread.
#include <string>
#include <string_view>

namespace seegrasp::nn {

enum class KernelIsa { Baseline, Avx2, Avx512 };

// What the CPU (and the operating system: saved vector registers) supports.
struct CpuFeatures {
  bool avx2_fma = false;     // AVX2 and FMA
  bool avx512 = false;       // AVX-512 F, BW, VL and DQ
  bool avx512_vnni = false;  // AVX-512 VNNI (int8 dot products)
  bool avx512_bf16 = false;  // AVX-512 BF16 (vdpbf16ps: bfloat16 dot products, float32 sums)
  bool amx_bf16 = false;     // AMX-BF16 tiles (reported only: no kernels use them yet)
};
CpuFeatures cpu_features();

// The copy in use: SEEGRASP_KERNELS if set, else the widest supported. Throws ConfigError (on
// the first call) if SEEGRASP_KERNELS names an unknown or unsupported copy.
KernelIsa kernel_isa();
// Whether the copy in use also has the bfloat16 products (AVX-512 BF16) that bf16 training
// (TrainingOptions::precision) needs. Same throws as kernel_isa().
bool bf16_products_available();

// "baseline", "avx2", "avx512".
std::string_view kernel_isa_name(KernelIsa isa);
// One line for reports: the copy in use, why, and what the CPU and the build offer, e.g.
// "avx512 (widest the CPU supports; CPU: avx2+fma avx512 vnni bf16; build: portable x86-64)".
std::string kernel_report();

// The multiply-add peak of the copy in use, measured: `threads` threads (0: default_threads())
// each run a loop of independent vector multiply-adds (and, where available, bf16 dot products)
// for about `seconds`, all at once. A figure per thread is its operations over its own CPU time
// (what a core gives while it runs, whatever else the machine does); `*_gflops` sums them, the
// peak of `threads` dedicated cores. `*_wall_gflops` is the same work over the wall time: lower
// than the sum when another process held a core meanwhile (`contended`).
struct PeakFlops {
  int threads = 0;
  double fp32_gflops = 0;       // sum over the threads of flops / thread CPU second
  double fp32_wall_gflops = 0;  // all threads' flops / wall second
  double bf16_gflops = 0;       // the same for bf16 dot products (2 flops per product); 0 if none
  double bf16_wall_gflops = 0;
  // Wall time exceeded the slowest thread's CPU time by more than 10% in either loop.
  bool contended = false;
};
PeakFlops measure_peak_flops(int threads = 0, double seconds = 0.25);

}  // namespace seegrasp::nn
