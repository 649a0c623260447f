#pragma once
// The network's layer kernels that work on whole matrices and vectors (row-major [batch,
// features]): the GEMM of the head's training products, the head's matrix-vector products, the
// int8 quantisation, dropout and the loss; and the layer shapes. The convolutions and pools run
// on channels-last maps through kernel_table.hpp (training_branch.hpp, branch_plan.hpp).
// Internal to the nn module: the tests (which compare them with naive references) and the
// benchmarks include this header through a private include path.
//
// Threading: every kernel is single-threaded and reentrant; run several at once on disjoint
// outputs, each thread with its own Scratch. Results do not depend on which thread runs them.
// Allocation: a kernel allocates only when its Scratch must grow (the first call with a given
// shape); after that, never.
// Nothing here throws; shapes are the caller's contract (checked by the sessions).
#include <cstddef>
#include <cstdint>
#include <span>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/tensor.hpp"

namespace seegrasp::nn::layers {

// Reusable scratch memory for the kernels (GEMM packing).
class Scratch {
 public:
  // At least `n` floats, 64-byte aligned, contents undefined; the same memory each call unless
  // `n` exceeds every earlier request (then it reallocates).
  float* packing(std::size_t n) {
    if (packing_.size() < n) packing_ = FloatBuffer(n);
    return packing_.data();
  }
  // Bytes held, for memory reports.
  std::size_t bytes() const { return packing_.size() * sizeof(float); }

 private:
  FloatBuffer packing_;
};

// ---- GEMM -----------------------------------------------------------------------------------
// What the products of a GEMM (and of the training branch's convolutions) multiply:
// float32 operands, or both operands rounded to bfloat16 (nearest even; float32 subnormals to
// zero) with the products summed in float32 (AVX-512 BF16 only: kernels.hpp's
// bf16_products_available(); asking for it elsewhere is the caller's error). Operands, results
// and every other step stay float32 either way.
enum class Products { F32, Bf16 };

// C = beta * C + alpha * op(A) * op(B), all row-major. op(A) is m x k: A is m x k (lda >= k), or
// with trans_a, A is k x m (lda >= m). op(B) is k x n likewise. C is m x n (ldc >= n).
// beta = 0 ignores C's old contents (NaN included). A blocked, packed kernel (single-threaded, the
// run-time chosen copy: kernels.hpp) with packing buffers from `scratch`. With Products::Bf16,
// alpha scales op(A) before it is rounded.
void gemm(bool trans_a, bool trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc, Scratch& scratch,
          Products products = Products::F32);
// The packing floats gemm() takes from Scratch::packing for an m x n x k product (either
// transposition), so that callers can size a Scratch before a hot loop.
std::size_t gemm_packing_floats(int m, int n, int k, Products products = Products::F32);

// ---- matrix-vector (batch-1 fully connected layers) ----------------------------------------
// y[r] = (accumulate ? y[r] : 0) + sum_j w[r * ldw + j] * x[j] for r in [0, rows), j in [0, cols).
// Memory-bound: streams the weights once (AVX-512 when compiled for it).
void gemv(int rows, int cols, const float* w, std::ptrdiff_t ldw, const float* x, float* y,
          bool accumulate);
// The same with bfloat16 weights (raw 16-bit patterns, round-to-nearest-even from float32);
// x and the accumulation stay float32, so only the weights lose precision (8 mantissa bits).
void gemv_bf16(int rows, int cols, const std::uint16_t* w, std::ptrdiff_t ldw, const float* x,
               float* y, bool accumulate);
// The same with int8 weights and one float scale per row: the weight is scale[r] * w[r * ldw + j].
// x and the accumulation stay float32.
void gemv_int8(int rows, int cols, const std::int8_t* w, std::ptrdiff_t ldw, const float* scale,
               const float* x, float* y, bool accumulate);
// Symmetric per-row int8 quantisation: scale[r] = max_j |w[r][j]| / 127 (1 for an all-zero row),
// q[r * cols + j] = round(w[r][j] / scale[r]) (ties away from zero), in [-127, 127].
void quantize_rows_int8(int rows, int cols, const float* w, std::ptrdiff_t ldw, std::int8_t* q,
                        float* scale);
// (bfloat16 conversions: nn/half.hpp.)

// ---- shapes -----------------------------------------------------------------------------------
// Conv2d: x [in_channels, in_height, in_width] -> y [out_channels, out_height, out_width];
// weight [out_channels, in_channels, kernel, kernel], bias [out_channels]. Square kernel, the
// same stride and zero padding on both axes, as torch.nn.Conv2d(in, out, kernel, stride, padding).
struct ConvShape {
  int in_channels = 0, in_height = 0, in_width = 0;
  int out_channels = 0, kernel = 1, stride = 1, padding = 0;

  int out_height() const { return (in_height + 2 * padding - kernel) / stride + 1; }
  int out_width() const { return (in_width + 2 * padding - kernel) / stride + 1; }
  int positions() const { return out_height() * out_width(); }      // implicit GEMM rows
  int patch_size() const { return in_channels * kernel * kernel; }  // implicit GEMM depth
  std::size_t input_size() const { return std::size_t(in_channels) * in_height * in_width; }
  std::size_t output_size() const { return std::size_t(out_channels) * positions(); }
  std::size_t weight_size() const { return std::size_t(out_channels) * patch_size(); }
};

// MaxPool2d (kernel 3, stride 2, no padding, floor mode: torch.nn.MaxPool2d(3, 2)).
struct PoolShape {
  int channels = 0, in_height = 0, in_width = 0, kernel = 3, stride = 2;
  int out_height() const { return (in_height - kernel) / stride + 1; }
  int out_width() const { return (in_width - kernel) / stride + 1; }
  std::size_t input_size() const { return std::size_t(channels) * in_height * in_width; }
  std::size_t output_size() const { return std::size_t(channels) * out_height() * out_width(); }
};

// ---- AdaptiveAvgPool2d ----------------------------------------------------------------------
// PyTorch's bins: output i averages inputs [floor(i * in / out), ceil((i + 1) * in / out)), so an
// input smaller than the output is upsampled (bins overlap and repeat).
struct AdaptivePoolShape {
  int channels = 0, in_height = 0, in_width = 0, out_height = 6, out_width = 6;
  std::size_t input_size() const { return std::size_t(channels) * in_height * in_width; }
  std::size_t output_size() const { return std::size_t(channels) * out_height * out_width; }
};
inline int adaptive_bin_begin(int i, int in, int out) { return (i * in) / out; }
inline int adaptive_bin_end(int i, int in, int out) { return ((i + 1) * in + out - 1) / out; }

// ---- Dropout --------------------------------------------------------------------------------
// Fills mask with 0 (probability p) or 1 / (1 - p), one rng.uniform() per entry, so that
// y = x * mask keeps the expectation (torch.nn.Dropout's scaling). p = 0 gives all ones.
void dropout_mask(float p, Rng& rng, std::span<float> mask);

// ---- Loss -----------------------------------------------------------------------------------
// torch.nn.MSELoss (mean): mean over all entries of (y - t)^2, accumulated in double. When
// dy is not empty it receives d loss / d y = 2 (y - t) / n.
double mse_loss(std::span<const float> y, std::span<const float> t, std::span<float> dy = {});

}  // namespace seegrasp::nn::layers
