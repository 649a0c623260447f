#pragma once
// The network's layer kernels, one image (CHW) or one batch (row-major [batch, features]) at a
// time, float32. They are what the sessions (InferenceSession, TrainingSession) are built from.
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

// Reusable scratch memory for the kernels (im2col columns, their gradient, GEMM packing).
class Scratch {
 public:
  // Each returns at least `n` floats, 64-byte aligned, contents undefined; the same memory each
  // call unless `n` exceeds every earlier request (then it reallocates).
  float* columns(std::size_t n) { return grow(columns_, n); }
  float* column_gradients(std::size_t n) { return grow(column_gradients_, n); }
  float* packing(std::size_t n) { return grow(packing_, n); }
  float* staging(std::size_t n) { return grow(staging_, n); }
  // Bytes held, for memory reports.
  std::size_t bytes() const {
    return (columns_.size() + column_gradients_.size() + packing_.size() + staging_.size()) *
           sizeof(float);
  }

 private:
  static float* grow(FloatBuffer& buffer, std::size_t n) {
    if (buffer.size() < n) buffer = FloatBuffer(n);
    return buffer.data();
  }
  FloatBuffer columns_, column_gradients_, packing_, staging_;
};

// ---- GEMM -----------------------------------------------------------------------------------
// What the products of a GEMM (and of the convolutions and linear layers built on it) multiply:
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

// ---- Conv2d ---------------------------------------------------------------------------------
// One image: x [in_channels, in_height, in_width] -> y [out_channels, out_height, out_width];
// weight [out_channels, in_channels, kernel, kernel], bias [out_channels]. Square kernel, the
// same stride and zero padding on both axes, as torch.nn.Conv2d(in, out, kernel, stride, padding).
struct ConvShape {
  int in_channels = 0, in_height = 0, in_width = 0;
  int out_channels = 0, kernel = 1, stride = 1, padding = 0;

  int out_height() const { return (in_height + 2 * padding - kernel) / stride + 1; }
  int out_width() const { return (in_width + 2 * padding - kernel) / stride + 1; }
  int positions() const { return out_height() * out_width(); }      // GEMM n
  int patch_size() const { return in_channels * kernel * kernel; }  // GEMM k
  std::size_t input_size() const { return std::size_t(in_channels) * in_height * in_width; }
  std::size_t output_size() const { return std::size_t(out_channels) * positions(); }
  std::size_t weight_size() const { return std::size_t(out_channels) * patch_size(); }
};

// Unfolds the receptive fields of output positions [p_begin, p_end) (p = oy * out_width + ox)
// into col [patch_size, p_end - p_begin] (row r = (c * kernel + ky) * kernel + kx), zeros where
// the window overlaps the padding. Rows are `ld` floats apart (0: p_end - p_begin).
void im2col(const ConvShape& shape, const float* x, float* col, int p_begin, int p_end, int ld = 0);
// The adjoint of im2col over all positions: dx = sum of col's entries at their source pixels
// (dx is overwritten). col's rows are `ld` floats apart (0: positions()).
void col2im(const ConvShape& shape, const float* col, float* dx, int ld = 0);

// y[:, p] = bias + weight * patch(p) for p in [p_begin, p_end) (p_end < 0: all positions), then
// max(., 0) when `relu`. Only those columns of y are written (y is the whole output, row stride
// positions()), so threads can split the positions.
void conv2d_forward(const ConvShape& shape, const float* x, const float* weight, const float* bias,
                    float* y, Scratch& scratch, bool relu = false, int p_begin = 0, int p_end = -1);

// Gradients of one image: dweight += dy * col(x)^T, dbias += row sums of dy, and, when dx is not
// null, dx = col2im(weight^T * dy) (overwritten). dy is the gradient at the output (already
// through any ReLU).
void conv2d_backward(const ConvShape& shape, const float* x, const float* weight, const float* dy,
                     float* dweight, float* dbias, float* dx, Scratch& scratch);

// The same on `count` images at once: one GEMM over all their positions, which amortises
// packing the weights when each image has few positions (the small maps of the later layers).
// x[g], y[g], dy[g], dx[g] are image g's buffers; dx may be null (no input gradient). The
// weight and bias gradients are summed over the images.
// `products`: what the GEMMs multiply (Products::Bf16: see gemm()).
void conv2d_forward_images(const ConvShape& shape, int count, const float* const* x,
                           const float* weight, const float* bias, float* const* y,
                           Scratch& scratch, bool relu, Products products = Products::F32);
void conv2d_backward_images(const ConvShape& shape, int count, const float* const* x,
                            const float* weight, const float* const* dy, float* dweight,
                            float* dbias, float* const* dx, Scratch& scratch,
                            Products products = Products::F32);
// conv2d_backward_images in its two halves, so that each can be timed: the images' output
// gradients side by side, [out_channels][count * positions] (dy[0] itself when count is 1, else
// a copy in scratch.staging()), then the weight and bias gradients from it (im2col of x in
// scratch.columns()), and the input gradients (scratch.column_gradients()).
const float* stage_output_gradients(const ConvShape& shape, int count, const float* const* dy,
                                    Scratch& scratch);
void conv2d_weight_gradient_images(const ConvShape& shape, int count, const float* const* x,
                                   const float* staged_dy, float* dweight, float* dbias,
                                   Scratch& scratch, Products products = Products::F32);
void conv2d_input_gradient_images(const ConvShape& shape, int count, const float* weight,
                                  const float* staged_dy, float* const* dx, Scratch& scratch,
                                  Products products = Products::F32);

// ---- ReLU -----------------------------------------------------------------------------------
// y = max(x, 0); x and y may be the same buffer.
void relu_forward(std::span<const float> x, std::span<float> y);
// dy *= (y > 0), in place; y is the ReLU's output.
void relu_backward(std::span<const float> y, std::span<float> dy);

// ---- MaxPool2d (kernel 3, stride 2, no padding, floor mode: torch.nn.MaxPool2d(3, 2)) ---------
struct PoolShape {
  int channels = 0, in_height = 0, in_width = 0, kernel = 3, stride = 2;
  int out_height() const { return (in_height - kernel) / stride + 1; }
  int out_width() const { return (in_width - kernel) / stride + 1; }
  std::size_t input_size() const { return std::size_t(channels) * in_height * in_width; }
  std::size_t output_size() const { return std::size_t(channels) * out_height() * out_width(); }
};
// Channels [c_begin, c_end) (c_end < 0: all). argmax (optional) receives, per output, the index
// of the winning input within its channel plane (iy * in_width + ix); ties go to the first in
// row-major window order and NaN wins, as in PyTorch.
void maxpool_forward(const PoolShape& shape, const float* x, float* y, std::int32_t* argmax,
                     int c_begin = 0, int c_end = -1);
// dx = 0, then dx[argmax] += dy (overlapping windows accumulate).
void maxpool_backward(const PoolShape& shape, const float* dy, const std::int32_t* argmax,
                      float* dx);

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
void adaptive_avgpool_forward(const AdaptivePoolShape& shape, const float* x, float* y,
                              int c_begin = 0, int c_end = -1);
// dx overwritten.
void adaptive_avgpool_backward(const AdaptivePoolShape& shape, const float* dy, float* dx);

// ---- Linear (batched, torch.nn.Linear) -------------------------------------------------------
// y [batch, out] = x [batch, in] * weight^T + bias; weight [out, in] (row stride ldw >= in);
// x row stride ldx, y row stride ldy.
void linear_forward(int batch, int in, int out, const float* x, int ldx, const float* weight,
                    int ldw, const float* bias, float* y, int ldy, Scratch& scratch);
// dweight += dy^T x, dbias += column sums of dy (in batch order), dx = dy * weight (overwritten,
// skipped when null).
void linear_backward(int batch, int in, int out, const float* x, int ldx, const float* weight,
                     int ldw, const float* dy, int lddy, float* dweight, int lddw, float* dbias,
                     float* dx, int lddx, Scratch& scratch);

// ---- Dropout --------------------------------------------------------------------------------
// Fills mask with 0 (probability p) or 1 / (1 - p), one rng.uniform() per entry, so that
// y = x * mask keeps the expectation (torch.nn.Dropout's scaling). p = 0 gives all ones.
void dropout_mask(float p, Rng& rng, std::span<float> mask);

// ---- Loss -----------------------------------------------------------------------------------
// torch.nn.MSELoss (mean): mean over all entries of (y - t)^2, accumulated in double. When
// dy is not empty it receives d loss / d y = 2 (y - t) / n.
double mse_loss(std::span<const float> y, std::span<const float> t, std::span<float> dy = {});

}  // namespace seegrasp::nn::layers
