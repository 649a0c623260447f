// The vector kernels, written once over the small vector vocabulary of simd_*.hpp and compiled
// once per instruction set by kernels_<isa>.cpp. No include guard: each of those files includes
// it once, after defining
//   SEEGRASP_ISA           the namespace of this copy (isa_avx512, ...)
//   kMR, kNV               the GEMM register tile: kMR rows of C x kNV vectors of kW columns
//   kKC, kMC, kNC          GEMM blocking: depth, rows and columns per packed block
//   kConvMR, kConvNV, kConvKC   the same for the channels-last convolution
//   kWinoMR, kWinoNV       and for Winograd's products
// and including its simd_*.hpp.
//
// Everything here lives in that per-ISA namespace and uses no standard-library templates, so no
// function compiled with wider instructions can be merged by the linker with a copy that other
// code calls on a CPU without them.
//
// Arithmetic order: every output element is a sum over k in increasing order, in one vector
// lane, whatever the tile it falls in, the thread that computes it or the part of the range a
// caller asks for. Results therefore do not depend on how callers split the work.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "../kernel_table.hpp"

namespace seegrasp::nn::SEEGRASP_ISA {

using detail::WinogradGeometry;

constexpr int kNR = kNV * kW;
static_assert(kMC % kMR == 0 && kNC % kNR == 0, "blocks hold whole tiles");

inline int imin(int a, int b) { return a < b ? a : b; }
inline int imax(int a, int b) { return a > b ? a : b; }
inline int ceil_div(int a, int b) { return (a + b - 1) / b; }
inline int round_up(int a, int b) { return ceil_div(a, b) * b; }

enum class Init { Zero, Load, RowBias };

}  // namespace seegrasp::nn::SEEGRASP_ISA

#include "impl_tile.hpp"
#include "impl_gemm.hpp"
#include "impl_gemv.hpp"
#include "impl_conv_hwc.hpp"
#include "impl_pool.hpp"
#include "impl_winograd.hpp"
#include "impl_elementwise.hpp"
#include "impl_peak.hpp"

namespace seegrasp::nn::SEEGRASP_ISA {

// ---- the table -------------------------------------------------------------------------------
detail::KernelTable make_table(KernelIsa isa) {
  detail::KernelTable t;
  t.isa = isa;
  t.lanes = kW;
  t.mr = kMR;
  t.nr = kNR;
  t.kc = kKC;
  t.conv_rows = kConvMR;
  t.conv_cols = kConvNV * kW;
  t.wino_rows = kWinoMR;
  t.wino_cols = kWinoNV * kW;
  t.gemm_workspace = gemm_workspace;
  t.gemm = gemm;
  t.gemv_f32 = gemv_f32;
  t.gemv_bf16 = gemv_bf16;
  t.gemv_s8 = gemv_s8;
  t.conv_weights_floats = conv_weights_floats;
  t.conv_pack_weights = conv_pack_weights;
  t.conv_direct = conv_direct;
  t.maxpool_hwc = maxpool_hwc;
  t.maxpool_hwc_argmax = maxpool_hwc_argmax;
  t.conv_weight_gradient = conv_weight_gradient;
  t.winograd_weights_floats = winograd_weights_floats;
  t.winograd_pack_weights = winograd_pack_weights;
  t.winograd_input = winograd_input;
  t.winograd_multiply = winograd_multiply;
  t.winograd_output = winograd_output;
  t.relu_mask = relu_mask;
  t.adam = adam;
  t.peak_chains = kPeakChains;
  t.fma_peak = fma_peak;
  return t;
}

}  // namespace seegrasp::nn::SEEGRASP_ISA

