#pragma once
// The vector kernels behind layers.hpp and the sessions: one table of functions per instruction
// set (src/nn/isa/kernels_*.cpp, each compiled with its own -m flags), the one in use picked at
// run time from the CPU's features (kernels.cpp). Internal to the nn module (the tests include
// it through a private include path).
//
// Layouts the kernels share with their callers:
// - GEMM tiles: a register tile is mr rows x nr columns of C; nr is a whole number of vectors
//   (lanes floats each). Rows are broadcast from A, columns are vector loads from B.
// - Inference activations are channels last (HWC): pixel (y, x), channel c of a map with row
//   stride `row` floats is at data[y * row + x * channels + c]. Layers read zero-padded maps
//   (the padding written once, never touched again) and write into the next layer's padded map.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "layers.hpp"
#include "seegrasp/nn/kernels.hpp"

namespace seegrasp::nn::detail {

// Whether this CPU can run `isa`'s kernels and this build has them.
bool kernel_isa_supported(KernelIsa isa);
// Every supported copy, narrowest first (for tests that run each).
std::vector<KernelIsa> supported_kernel_isas();
// Switches the copy in use, for the whole process: for layers.hpp's kernels (the training head's
// GEMMs among them) from the next call on, for sessions built afterwards (an inference session
// and a training session's branch keep the copy they were built with). For tests and benchmarks
// that compare copies; not thread-safe against kernels running meanwhile, and a bf16 training
// session must not outlive a switch to a copy without bf16 products. Throws ConfigError if `isa`
// is not supported.
void set_kernel_isa(KernelIsa isa);

// A convolution as an implicit GEMM: rows are output positions, columns output channels, depth
// k = (ky, kx, c). Row p's depth k reads input[p_in[p] + k_offset[k]] (the input zero-padded so
// that every offset is inside it); row p's output starts at output[p_out[p]].
struct DirectConv {
  int depth = 0, positions = 0, out_channels = 0;
  const std::int32_t* k_offset = nullptr;
  const std::int32_t* p_in = nullptr;
  const std::int32_t* p_out = nullptr;
};

// The weight gradient of a convolution, channels last: dW^T[k][o] += sum over positions p of
// x[p_in[p] + k_offset[k]] dy[p_dy[p] + o] (the sum in increasing p). Positions may run over
// several images (their offsets then lie in different images' maps).
struct WeightGradient {
  int depth = 0, positions = 0, out_channels = 0;
  const std::int32_t* k_offset = nullptr;
  const std::int32_t* p_in = nullptr;
  const std::int32_t* p_dy = nullptr;
};

// The bf16 forms (conv_avx512_bf16.cpp). DirectConvBf16: conv_direct over a bf16 copy of the
// map (element offsets as the float map's), depth in pairs: pair j is the 32-bit word at
// input + p_in[p] + pair_offset[j]. WeightGradientBf16: the sum runs over pairs of positions;
// pair j's x values are the word at x_pairs + pair_in[j] + k_offset[k] of a pair map, its dy
// vector at dy_pairs + pair_dy[j] (words).
struct DirectConvBf16 {
  int pairs = 0, positions = 0, out_channels = 0;
  const std::int32_t* pair_offset = nullptr;
  const std::int32_t* p_in = nullptr;
  const std::int32_t* p_out = nullptr;
};
struct WeightGradientBf16 {
  int depth = 0, pairs = 0, out_channels = 0;
  const std::int32_t* k_offset = nullptr;
  const std::int32_t* pair_in = nullptr;
  const std::int32_t* pair_dy = nullptr;
};

// Max pool over channels-last maps: window kernel x kernel, stride; in_row / out_row are the
// maps' row strides in floats (pixel stride: channels).
struct PoolHwc {
  int channels = 0, kernel = 3, stride = 2, out_height = 0, out_width = 0;
  int in_row = 0, out_row = 0;
};

// Winograd F(m x m, r x r) on a "same" convolution (stride 1, padding (r - 1) / 2, output the
// size of the input), channels last. The input map is read from its padded origin: tile t =
// (ty, tx) reads the alpha x alpha window at rows ty * m.., columns tx * m.. (in_row floats per
// row), so the padded map must hold tiles_y * m + r - 1 rows and as many columns.
// Transformed input V: [alpha^2][tile_stride][in_channels]; products M:
// [tile_stride][alpha^2][out_channels_padded]; transformed weights U: per alpha^2 panels of
// wino_cols output channels, [panel][in_channels][panel width].
struct WinogradGeometry {
  int m = 0, r = 0, alpha = 0;
  const float* bt = nullptr;  // alpha x alpha, input transform B^T (row-major)
  const float* g = nullptr;   // alpha x r, weight transform G
  const float* at = nullptr;  // m x alpha, output transform A^T
  int in_channels = 0, out_channels = 0, height = 0, width = 0;
  int tiles_y = 0, tiles_x = 0, tiles = 0;
  int tile_stride = 0;  // tiles rounded up to whole register tiles
  int in_row = 0;       // floats per row of the padded input map
  int out_row = 0;      // floats per row of the output map
  int lanes = 0;
  int out_channels_padded() const { return (out_channels + lanes - 1) / lanes * lanes; }
};

// One Adam step's scalars (torch.optim.Adam's, rounded to float32 as it does).
struct AdamStep {
  float beta1 = 0, beta2 = 0, one_minus_beta1 = 0, one_minus_beta2 = 0;
  float step_size = 0;   // learning rate / (1 - beta1^t)
  float bias2_sqrt = 0;  // sqrt(1 - beta2^t)
  float epsilon = 0;
};

struct KernelTable {
  KernelIsa isa = KernelIsa::Baseline;
  int lanes = 4;  // floats per vector
  int mr = 4, nr = 8, kc = 256;

  // ---- general GEMM (layers::gemm's contract) ----
  std::size_t (*gemm_workspace)(int m, int n, int k) = nullptr;
  void (*gemm)(bool trans_a, bool trans_b, int m, int n, int k, float alpha, const float* a,
               int lda, const float* b, int ldb, float beta, float* c, int ldc,
               float* workspace) = nullptr;
  // The same contract with op(A) and op(B) rounded to bfloat16 (nearest even) as they are
  // packed: products of bf16 values are exact in float32 and summed in float32 (vdpbf16ps,
  // pairs of k at a time). Null where the CPU has no AVX-512 BF16. Its workspace is in floats.
  std::size_t (*gemm_bf16_workspace)(int m, int n, int k) = nullptr;
  void (*gemm_bf16)(bool trans_a, bool trans_b, int m, int n, int k, float alpha, const float* a,
                    int lda, const float* b, int ldb, float beta, float* c, int ldc,
                    float* workspace) = nullptr;

  // ---- bf16 convolutions of mixed-precision training (null without AVX-512 BF16) ----
  // y[i] = bf16(x[i]) (nearest even, float32 subnormals to zero).
  void (*to_bf16)(const float* x, std::uint16_t* y, std::size_t n) = nullptr;
  // The pair map: y[e] = (bf16(x[e]), bf16(x[e + partner])), the partner 0 at e + partner >= n.
  void (*pair_bf16)(const float* x, std::size_t n, std::ptrdiff_t partner,
                    std::uint32_t* y) = nullptr;
  // out[c] = (bf16(a[c]), bf16(b[c])) for c < n; b null: (bf16(a[c]), 0).
  void (*interleave_bf16)(const float* a, const float* b, int n, std::uint32_t* out) = nullptr;
  // Depth pairs of a kernel (per ky, the (kx, c) row rounded up to even), the packed weights'
  // size in words, and their packing from [out][in][kernel][kernel].
  int (*conv_bf16_pairs)(int in_channels, int kernel) = nullptr;
  std::size_t (*conv_bf16_weights_words)(int out_channels, int in_channels, int kernel) = nullptr;
  void (*conv_pack_weights_bf16)(int out_channels, int in_channels, int kernel,
                                 const float* weight, std::uint32_t* packed) = nullptr;
  // conv_direct's contract over a bf16 map.
  void (*conv_direct_bf16)(const DirectConvBf16& d, const std::uint32_t* packed,
                           const float* bias, const std::uint16_t* input, float* output,
                           int p_begin, int p_end, int o_begin, int o_end,
                           bool relu) = nullptr;
  // conv_weight_gradient's contract over a pair map and interleaved dy.
  void (*conv_weight_gradient_bf16)(const WeightGradientBf16& d, const std::uint32_t* x_pairs,
                                    const std::uint32_t* dy_pairs, float* dw, int ld,
                                    int k_begin, int k_end) = nullptr;

  // ---- element-wise (impl_elementwise.hpp) ----
  // out[i] = a[i] > 0 ? g[i] : 0.
  void (*relu_mask)(const float* a, const float* g, float* out, int n) = nullptr;
  // The Adam update of n parameters (w, its gradient g, the moments m and v).
  void (*adam)(const AdamStep& s, std::size_t n, float* w, const float* g, float* m,
               float* v) = nullptr;

  // ---- the multiply-add peak (measure_peak_flops) ----
  // `iterations` rounds of peak_chains independent vector FMAs: iterations * peak_chains *
  // lanes * 2 flops. bf16_peak: the same count of bf16 dot-product instructions, each 2 * lanes
  // products (4 flops per lane); null where absent.
  int peak_chains = 0;
  float (*fma_peak)(long iterations) = nullptr;
  float (*bf16_peak)(long iterations) = nullptr;

  // ---- matrix-vector (layers::gemv's contract; int8 rows scaled by scale[r]) ----
  void (*gemv_f32)(int rows, int cols, const float* w, std::ptrdiff_t ldw, const float* x,
                   float* y, bool accumulate) = nullptr;
  void (*gemv_bf16)(int rows, int cols, const std::uint16_t* w, std::ptrdiff_t ldw,
                    const float* x, float* y, bool accumulate) = nullptr;
  void (*gemv_s8)(int rows, int cols, const std::int8_t* w, std::ptrdiff_t ldw,
                  const float* scale, const float* x, float* y, bool accumulate) = nullptr;

  // ---- channels-last convolution ----
  int conv_rows = 4, conv_cols = 8;  // its register tile (positions x output channels)
  std::size_t (*conv_weights_floats)(int out_channels, int depth) = nullptr;
  // weight: [out_channels][in_channels][kernel][kernel] (PyTorch's layout).
  void (*conv_pack_weights)(int out_channels, int in_channels, int kernel, const float* weight,
                            float* packed) = nullptr;
  // Output positions [p_begin, p_end) x channels [o_begin, o_end) (o_begin a multiple of lanes):
  // bias + W x input, then max(., 0) if relu. Nothing else of the output is touched.
  void (*conv_direct)(const DirectConv& d, const float* packed, const float* bias,
                      const float* input, float* output, int p_begin, int p_end, int o_begin,
                      int o_end, bool relu) = nullptr;
  // Channels [c_begin, c_end) (c_begin a multiple of lanes) of every output pixel; x and y at
  // their (0, 0) pixel.
  void (*maxpool_hwc)(const PoolHwc& p, const float* x, float* y, int c_begin,
                      int c_end) = nullptr;
  // maxpool_hwc for every channel, and argmax[(oy * out_width + ox) * channels + c] = the
  // winning input pixel iy * in_width + ix (PyTorch's rule: the first maximum in row-major
  // window order, a NaN wins).
  void (*maxpool_hwc_argmax)(const PoolHwc& p, int in_width, const float* x, float* y,
                             std::int32_t* argmax) = nullptr;
  // dW^T rows [k_begin, k_end), every output channel (WeightGradient); rows ld floats apart.
  void (*conv_weight_gradient)(const WeightGradient& d, const float* x, const float* dy,
                               float* dw, int ld, int k_begin, int k_end) = nullptr;

  // ---- Winograd convolution ----
  int wino_rows = 4, wino_cols = 8;  // its register tile (tiles x output channels)
  std::size_t (*winograd_weights_floats)(const WinogradGeometry& g) = nullptr;
  // weight: [out_channels][in_channels][r][r] (PyTorch's layout).
  void (*winograd_pack_weights)(const WinogradGeometry& g, const float* weight,
                                float* packed) = nullptr;
  // V for tiles [t_begin, t_end) of the padded input x (at its padded origin); tiles past
  // `tiles` (up to tile_stride) are zeroed.
  void (*winograd_input)(const WinogradGeometry& g, const float* x, int t_begin, int t_end,
                         float* v) = nullptr;
  // M = V x U for output channels [o_begin, o_end) (o_begin a multiple of wino_cols).
  void (*winograd_multiply)(const WinogradGeometry& g, const float* v, const float* u, float* m,
                            int o_begin, int o_end) = nullptr;
  // The output map (y at its pixel (0, 0)) for output channels [o_begin, o_end):
  // A^T M A + bias, max(., 0) if relu.
  void (*winograd_output)(const WinogradGeometry& g, const float* m, const float* bias, float* y,
                          int o_begin, int o_end, bool relu) = nullptr;
};

// The table for one instruction set; nullptr if this build has none for it (a build for a
// non-x86 target has only the baseline).
const KernelTable* kernel_table(KernelIsa isa);
// The table of kernel_isa() (see kernels.hpp).
const KernelTable& active_kernels();

}  // namespace seegrasp::nn::detail
