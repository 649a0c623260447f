// Run-time choice of the kernel copy: CPUID (and XGETBV, since the operating system must save the
// wider registers) say what the CPU offers; the widest copy it supports is used unless
// SEEGRASP_KERNELS asks for another.
#include "seegrasp/nn/kernels.hpp"

#include <atomic>
#include <cstdlib>
#include <string>
#include <vector>

#include "kernel_table.hpp"
#include "seegrasp/core/error.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#define SEEGRASP_X86 1
#else
#define SEEGRASP_X86 0
#endif

namespace seegrasp::nn {
namespace detail {
const KernelTable& baseline_kernels();
#if SEEGRASP_X86
const KernelTable& avx2_kernels();
const KernelTable& avx512_kernels();
#endif
}  // namespace detail

namespace {

#if SEEGRASP_X86
std::uint64_t xgetbv0() {
  std::uint32_t lo = 0, hi = 0;
  __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  return (std::uint64_t{hi} << 32) | lo;
}
#endif

CpuFeatures detect() {
  CpuFeatures f;
#if SEEGRASP_X86
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return f;
  const bool fma = (c >> 12) & 1u, osxsave = (c >> 27) & 1u, avx = (c >> 28) & 1u;
  if (!osxsave || !avx) return f;
  const std::uint64_t xcr0 = xgetbv0();
  const bool ymm_saved = (xcr0 & 0x6u) == 0x6u;
  const bool zmm_saved = (xcr0 & 0xe6u) == 0xe6u;  // + opmask, ZMM0-15 upper halves, ZMM16-31
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return f;
  const bool avx2 = (b >> 5) & 1u;
  const bool avx512f = (b >> 16) & 1u, avx512dq = (b >> 17) & 1u, avx512bw = (b >> 30) & 1u,
             avx512vl = (b >> 31) & 1u;
  const bool vnni = (c >> 11) & 1u;
  // AMX: the CPU's AMX-BF16 bit and the operating system saving the tile state (XCR0 17, 18).
  f.amx_bf16 = ((d >> 22) & 1u) && (xcr0 & 0x60000u) == 0x60000u;
  f.avx2_fma = ymm_saved && avx2 && fma;
  f.avx512 = f.avx2_fma && zmm_saved && avx512f && avx512dq && avx512bw && avx512vl;
  f.avx512_vnni = f.avx512 && vnni;
  unsigned a1 = 0, b1 = 0, c1 = 0, d1 = 0;
  if (__get_cpuid_count(7, 1, &a1, &b1, &c1, &d1)) f.avx512_bf16 = f.avx512 && ((a1 >> 5) & 1u);
#endif
  return f;
}

const detail::KernelTable* table_of(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::Baseline:
      return &detail::baseline_kernels();
#if SEEGRASP_X86
    case KernelIsa::Avx2:
      return cpu_features().avx2_fma ? &detail::avx2_kernels() : nullptr;
    case KernelIsa::Avx512:
      return cpu_features().avx512 ? &detail::avx512_kernels() : nullptr;
#endif
    default:
      return nullptr;
  }
}

KernelIsa widest() {
  for (KernelIsa isa : {KernelIsa::Avx512, KernelIsa::Avx2}) {
    if (detail::kernel_isa_supported(isa)) return isa;
  }
  return KernelIsa::Baseline;
}

// What SEEGRASP_KERNELS asks for, checked; the widest copy when unset.
KernelIsa from_environment() {
  const char* wanted = std::getenv("SEEGRASP_KERNELS");
  if (wanted == nullptr || *wanted == '\0') return widest();
  for (KernelIsa isa : {KernelIsa::Baseline, KernelIsa::Avx2, KernelIsa::Avx512}) {
    if (kernel_isa_name(isa) != wanted) continue;
    if (!detail::kernel_isa_supported(isa)) {
      throw ConfigError("SEEGRASP_KERNELS=" + std::string(wanted) +
                        ": this CPU or build cannot run these kernels (" + kernel_report() + ")");
    }
    return isa;
  }
  throw ConfigError("SEEGRASP_KERNELS=" + std::string(wanted) +
                    ": expected baseline, avx2 or avx512");
}

// -1 until first use; then the KernelIsa in use.
std::atomic<int> chosen{-1};
std::atomic<bool> from_env{false};

}  // namespace

CpuFeatures cpu_features() {
  static const CpuFeatures features = detect();
  return features;
}

KernelIsa kernel_isa() {
  int isa = chosen.load(std::memory_order_acquire);
  if (isa < 0) {
    const KernelIsa picked = from_environment();
    const char* wanted = std::getenv("SEEGRASP_KERNELS");
    from_env.store(wanted != nullptr && *wanted != '\0');
    int expected = -1;
    chosen.compare_exchange_strong(expected, static_cast<int>(picked));
    isa = chosen.load(std::memory_order_acquire);
  }
  return static_cast<KernelIsa>(isa);
}

bool bf16_products_available() { return detail::active_kernels().gemm_bf16 != nullptr; }

std::string_view kernel_isa_name(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::Avx2:
      return "avx2";
    case KernelIsa::Avx512:
      return "avx512";
    default:
      return "baseline";
  }
}

std::string kernel_report() {
  const CpuFeatures f = cpu_features();
  std::string cpu;
  if (f.avx2_fma) cpu += " avx2+fma";
  if (f.avx512) cpu += " avx512";
  if (f.avx512_vnni) cpu += " vnni";
  if (f.avx512_bf16) cpu += " bf16";
  if (f.amx_bf16) cpu += " amx-bf16 (unused)";
  if (cpu.empty()) cpu = " baseline only";
#ifdef SEEGRASP_NATIVE_BUILD
  const char* build = "-march=native (runs only on CPUs like the one that built it)";
#elif SEEGRASP_X86
  const char* build = "portable x86-64, kernels chosen at run time";
#else
  const char* build = "portable, baseline kernels only";
#endif
  const int isa = chosen.load();
  std::string in_use;
  if (isa < 0) {
    // Not used yet: say what the first use will pick, without choosing (a bad SEEGRASP_KERNELS
    // throws there, and its message calls this function).
    const char* wanted = std::getenv("SEEGRASP_KERNELS");
    in_use = wanted != nullptr && *wanted != '\0'
                 ? "SEEGRASP_KERNELS=" + std::string(wanted) + " (at first use)"
                 : std::string(kernel_isa_name(widest())) + " (widest the CPU supports)";
  } else {
    in_use = std::string(kernel_isa_name(static_cast<KernelIsa>(isa))) +
             (from_env.load() ? " (SEEGRASP_KERNELS)"
              : static_cast<KernelIsa>(isa) == widest() ? " (widest the CPU supports)"
                                                         : " (set_kernel_isa)");
  }
  return in_use + "; CPU:" + cpu + "; build: " + build;
}

namespace detail {

bool kernel_isa_supported(KernelIsa isa) { return table_of(isa) != nullptr; }

std::vector<KernelIsa> supported_kernel_isas() {
  std::vector<KernelIsa> out;
  for (KernelIsa isa : {KernelIsa::Baseline, KernelIsa::Avx2, KernelIsa::Avx512}) {
    if (kernel_isa_supported(isa)) out.push_back(isa);
  }
  return out;
}

void set_kernel_isa(KernelIsa isa) {
  if (!kernel_isa_supported(isa)) {
    throw ConfigError("kernel isa " + std::string(kernel_isa_name(isa)) +
                      ": this CPU or build cannot run these kernels (" + kernel_report() + ")");
  }
  from_env.store(false);
  chosen.store(static_cast<int>(isa), std::memory_order_release);
}

const KernelTable* kernel_table(KernelIsa isa) { return table_of(isa); }

const KernelTable& active_kernels() { return *table_of(kernel_isa()); }

}  // namespace detail
}  // namespace seegrasp::nn
