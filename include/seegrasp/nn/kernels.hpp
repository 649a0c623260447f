#pragma once
// Which vector kernels the network runs on. The library is built for any x86-64 CPU; its
// kernels exist in several copies compiled for wider instruction sets (AVX2 + FMA, AVX-512), and
// the widest the CPU supports is chosen at run time from CPUID. The environment variable
// SEEGRASP_KERNELS (baseline | avx2 | avx512) forces a narrower copy, for comparisons.
//
// Results of one copy do not depend on thread counts; copies differ from each other in the last
// bits (FMA contracts a multiply and an add into one rounding, the baseline copy has no FMA).
#include <string>
#include <string_view>
#include <vector>

namespace seegrasp::nn {

enum class KernelIsa { Baseline, Avx2, Avx512 };

// What the CPU (and the operating system: saved vector registers) supports.
struct CpuFeatures {
  bool avx2_fma = false;     // AVX2 and FMA
  bool avx512 = false;       // AVX-512 F, BW, VL and DQ
  bool avx512_vnni = false;  // AVX-512 VNNI (int8 dot products)
  bool avx512_bf16 = false;  // AVX-512 BF16
};
CpuFeatures cpu_features();

// Whether this CPU can run `isa`'s kernels and this build has them.
bool kernel_isa_supported(KernelIsa isa);
// Every supported copy, narrowest first (for tests that run each).
std::vector<KernelIsa> supported_kernel_isas();

// The copy in use: SEEGRASP_KERNELS if set, else the widest supported. Throws ConfigError (on
// the first call) if SEEGRASP_KERNELS names an unknown or unsupported copy.
KernelIsa kernel_isa();
// Switches the copy in use: for layers.hpp's kernels and training steps from the next call on,
// for inference sessions built afterwards (a session keeps the copy it prepared its weights
// for). For tests and benchmarks. Throws ConfigError if `isa` is not supported.
void set_kernel_isa(KernelIsa isa);

// "baseline", "avx2", "avx512".
std::string_view kernel_isa_name(KernelIsa isa);
// One line for reports: the copy in use, why, and what the CPU and the build offer, e.g.
// "avx512 (widest the CPU supports; CPU: avx2+fma avx512 vnni bf16; build: portable x86-64)".
std::string kernel_report();

}  // namespace seegrasp::nn
