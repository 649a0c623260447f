// Conv2d as im2col + GEMM. Output positions can be split across threads (each thread unfolds and
// multiplies its own columns), which is how the batch-1 tick uses both cores.
#include <algorithm>
#include <cstring>

#include "layers.hpp"

namespace seegrasp::nn::layers {

void im2col(const ConvShape& s, const float* x, float* col, int p_begin, int p_end, int ld) {
  const int ow = s.out_width();
  const int width = ld > 0 ? ld : p_end - p_begin;
  const int k = s.kernel;
  for (int c = 0; c < s.in_channels; ++c) {
    const float* plane = x + std::size_t(c) * s.in_height * s.in_width;
    for (int ky = 0; ky < k; ++ky) {
      for (int kx = 0; kx < k; ++kx) {
        float* dst = col + std::size_t((c * k + ky) * k + kx) * width;
        // The valid output columns for this kx: 0 <= ox * stride - padding + kx < in_width.
        const int shift = kx - s.padding;
        const int ox_lo = shift >= 0 ? 0 : (-shift + s.stride - 1) / s.stride;
        const int ox_hi_excl =
            s.in_width - shift <= 0 ? 0 : std::min(ow, (s.in_width - shift - 1) / s.stride + 1);
        int p = p_begin;
        while (p < p_end) {
          const int oy = p / ow;
          const int ox0 = p - oy * ow;
          const int ox1 = std::min(ow, ox0 + (p_end - p));
          // Column of output x-position ox in this row segment: base + ox.
          const int base = (p - p_begin) - ox0;
          const int iy = oy * s.stride - s.padding + ky;
          if (iy < 0 || iy >= s.in_height) {
            for (int ox = ox0; ox < ox1; ++ox) dst[base + ox] = 0.0f;
          } else {
            const float* row = plane + std::size_t(iy) * s.in_width;
            const int lo = std::max(ox0, ox_lo), hi = std::min(ox1, ox_hi_excl);
            for (int ox = ox0; ox < std::min(ox1, lo); ++ox) dst[base + ox] = 0.0f;
            if (s.stride == 1) {
              for (int ox = lo; ox < hi; ++ox) dst[base + ox] = row[ox + shift];
            } else {
              for (int ox = lo; ox < hi; ++ox) dst[base + ox] = row[ox * s.stride + shift];
            }
            for (int ox = std::max(ox0, hi); ox < ox1; ++ox) dst[base + ox] = 0.0f;
          }
          p += ox1 - ox0;
        }
      }
    }
  }
}

void col2im(const ConvShape& s, const float* col, float* dx, int ld) {
  std::memset(dx, 0, sizeof(float) * s.input_size());
  const int oh = s.out_height(), ow = s.out_width();
  const int positions = ld > 0 ? ld : oh * ow;
  const int k = s.kernel;
  for (int c = 0; c < s.in_channels; ++c) {
    float* plane = dx + std::size_t(c) * s.in_height * s.in_width;
    for (int ky = 0; ky < k; ++ky) {
      for (int kx = 0; kx < k; ++kx) {
        const float* src = col + std::size_t((c * k + ky) * k + kx) * positions;
        const int shift = kx - s.padding;
        const int ox_lo = shift >= 0 ? 0 : (-shift + s.stride - 1) / s.stride;
        const int ox_hi =
            s.in_width - shift <= 0 ? 0 : std::min(ow, (s.in_width - shift - 1) / s.stride + 1);
        for (int oy = 0; oy < oh; ++oy) {
          const int iy = oy * s.stride - s.padding + ky;
          if (iy < 0 || iy >= s.in_height) continue;
          float* row = plane + std::size_t(iy) * s.in_width;
          const float* srow = src + std::size_t(oy) * ow;
          if (s.stride == 1) {
            for (int ox = ox_lo; ox < ox_hi; ++ox) row[ox + shift] += srow[ox];
          } else {
            for (int ox = ox_lo; ox < ox_hi; ++ox) row[ox * s.stride + shift] += srow[ox];
          }
        }
      }
    }
  }
}

void conv2d_forward(const ConvShape& s, const float* x, const float* weight, const float* bias,
                    float* y, Scratch& scratch, bool relu, int p_begin, int p_end) {
  const int positions = s.positions();
  if (p_end < 0) p_end = positions;
  const int width = p_end - p_begin;
  if (width <= 0) return;
  const int k = s.patch_size();
  float* col = scratch.columns(std::size_t(k) * width);
  im2col(s, x, col, p_begin, p_end);
  for (int co = 0; co < s.out_channels; ++co) {
    float* row = y + std::size_t(co) * positions + p_begin;
    std::fill(row, row + width, bias[co]);
  }
  gemm(false, false, s.out_channels, width, k, 1.0f, weight, k, col, width, 1.0f, y + p_begin,
       positions, scratch);
  if (relu) {
    for (int co = 0; co < s.out_channels; ++co) {
      float* row = y + std::size_t(co) * positions + p_begin;
      for (int p = 0; p < width; ++p) row[p] = row[p] > 0.0f ? row[p] : 0.0f;
    }
  }
}

void conv2d_backward(const ConvShape& s, const float* x, const float* weight, const float* dy,
                     float* dweight, float* dbias, float* dx, Scratch& scratch) {
  const int positions = s.positions();
  const int k = s.patch_size();
  float* col = scratch.columns(std::size_t(k) * positions);
  im2col(s, x, col, 0, positions);
  gemm(false, true, s.out_channels, k, positions, 1.0f, dy, positions, col, positions, 1.0f,
       dweight, k, scratch);
  for (int co = 0; co < s.out_channels; ++co) {
    const float* row = dy + std::size_t(co) * positions;
    double sum = 0.0;
    for (int p = 0; p < positions; ++p) sum += row[p];
    dbias[co] += static_cast<float>(sum);
  }
  if (dx != nullptr) {
    float* dcol = scratch.column_gradients(std::size_t(k) * positions);
    gemm(true, false, k, positions, s.out_channels, 1.0f, weight, k, dy, positions, 0.0f, dcol,
         positions, scratch);
    col2im(s, dcol, dx);
  }
}

}  // namespace seegrasp::nn::layers

namespace seegrasp::nn::layers {

void conv2d_forward_images(const ConvShape& s, int count, const float* const* x,
                           const float* weight, const float* bias, float* const* y,
                           Scratch& scratch, bool relu, Products products) {
  const int p = s.positions(), k = s.patch_size(), width = count * p;
  float* col = scratch.columns(std::size_t(k) * width);
  float* out = scratch.staging(std::size_t(s.out_channels) * width);
  for (int g = 0; g < count; ++g) im2col(s, x[g], col + std::size_t(g) * p, 0, p, width);
  for (int co = 0; co < s.out_channels; ++co) {
    std::fill(out + std::size_t(co) * width, out + std::size_t(co + 1) * width, bias[co]);
  }
  gemm(false, false, s.out_channels, width, k, 1.0f, weight, k, col, width, 1.0f, out, width,
       scratch, products);
  for (int g = 0; g < count; ++g) {
    for (int co = 0; co < s.out_channels; ++co) {
      const float* src = out + std::size_t(co) * width + std::size_t(g) * p;
      float* dst = y[g] + std::size_t(co) * p;
      if (relu) {
        for (int i = 0; i < p; ++i) dst[i] = src[i] > 0.0f ? src[i] : 0.0f;
      } else {
        std::copy(src, src + p, dst);
      }
    }
  }
}

const float* stage_output_gradients(const ConvShape& s, int count, const float* const* dy,
                                    Scratch& scratch) {
  if (count == 1) return dy[0];
  const int p = s.positions(), width = count * p;
  float* grad = scratch.staging(std::size_t(s.out_channels) * width);
  for (int g = 0; g < count; ++g) {
    for (int co = 0; co < s.out_channels; ++co) {
      std::copy(dy[g] + std::size_t(co) * p, dy[g] + std::size_t(co + 1) * p,
                grad + std::size_t(co) * width + std::size_t(g) * p);
    }
  }
  return grad;
}

void conv2d_weight_gradient_images(const ConvShape& s, int count, const float* const* x,
                                   const float* grad, float* dweight, float* dbias,
                                   Scratch& scratch, Products products) {
  const int p = s.positions(), k = s.patch_size(), width = count * p;
  float* col = scratch.columns(std::size_t(k) * width);
  for (int g = 0; g < count; ++g) im2col(s, x[g], col + std::size_t(g) * p, 0, p, width);
  gemm(false, true, s.out_channels, k, width, 1.0f, grad, width, col, width, 1.0f, dweight, k,
       scratch, products);
  for (int co = 0; co < s.out_channels; ++co) {
    const float* row = grad + std::size_t(co) * width;
    double sum = 0.0;
    for (int i = 0; i < width; ++i) sum += row[i];
    dbias[co] += static_cast<float>(sum);
  }
}

void conv2d_input_gradient_images(const ConvShape& s, int count, const float* weight,
                                  const float* grad, float* const* dx, Scratch& scratch,
                                  Products products) {
  const int p = s.positions(), k = s.patch_size(), width = count * p;
  float* dcol = scratch.column_gradients(std::size_t(k) * width);
  gemm(true, false, k, width, s.out_channels, 1.0f, weight, k, grad, width, 0.0f, dcol, width,
       scratch, products);
  for (int g = 0; g < count; ++g) col2im(s, dcol + std::size_t(g) * p, dx[g], width);
}

void conv2d_backward_images(const ConvShape& s, int count, const float* const* x,
                            const float* weight, const float* const* dy, float* dweight,
                            float* dbias, float* const* dx, Scratch& scratch, Products products) {
  const float* grad = stage_output_gradients(s, count, dy, scratch);
  conv2d_weight_gradient_images(s, count, x, grad, dweight, dbias, scratch, products);
  if (dx != nullptr) conv2d_input_gradient_images(s, count, weight, grad, dx, scratch, products);
}

}  // namespace seegrasp::nn::layers
