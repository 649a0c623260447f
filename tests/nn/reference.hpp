#pragma once
// Naive double-precision references for the nn tests: direct loops, no im2col, no blocking, the
// textbook definitions (PyTorch's) written as plainly as possible.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/half.hpp"
#include "seegrasp/nn/image.hpp"
#include "layers.hpp"
#include "seegrasp/nn/parameters.hpp"

namespace seegrasp::nn::reference {

using Vec = std::vector<double>;

inline Vec random_vector(std::size_t n, std::uint64_t seed, double lo = -1.0, double hi = 1.0) {
  Rng rng(seed);
  Vec v(n);
  for (auto& x : v) x = rng.uniform(lo, hi);
  return v;
}

inline std::vector<float> to_float(const Vec& v) { return {v.begin(), v.end()}; }
inline Vec to_double(const float* p, std::size_t n) { return Vec(p, p + n); }

inline Vec conv2d(const layers::ConvShape& s, const Vec& x, const Vec& w, const Vec& b) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel;
  Vec y(s.output_size());
  for (int co = 0; co < s.out_channels; ++co)
    for (int oy = 0; oy < oh; ++oy)
      for (int ox = 0; ox < ow; ++ox) {
        double sum = b[co];
        for (int ci = 0; ci < s.in_channels; ++ci)
          for (int ky = 0; ky < k; ++ky)
            for (int kx = 0; kx < k; ++kx) {
              const int iy = oy * s.stride - s.padding + ky, ix = ox * s.stride - s.padding + kx;
              if (iy < 0 || iy >= s.in_height || ix < 0 || ix >= s.in_width) continue;
              sum += w[((co * s.in_channels + ci) * k + ky) * k + kx] *
                     x[(ci * s.in_height + iy) * s.in_width + ix];
            }
        y[(co * oh + oy) * ow + ox] = sum;
      }
  return y;
}

inline Vec relu(Vec x) {
  for (auto& v : x) v = v > 0 ? v : 0;
  return x;
}

inline Vec maxpool(const layers::PoolShape& s, const Vec& x) {
  const int oh = s.out_height(), ow = s.out_width();
  Vec y(s.output_size());
  for (int c = 0; c < s.channels; ++c)
    for (int oy = 0; oy < oh; ++oy)
      for (int ox = 0; ox < ow; ++ox) {
        double best = -INFINITY;
        for (int ky = 0; ky < s.kernel; ++ky)
          for (int kx = 0; kx < s.kernel; ++kx)
            best = std::max(
                best, x[(c * s.in_height + oy * s.stride + ky) * s.in_width + ox * s.stride + kx]);
        y[(c * oh + oy) * ow + ox] = best;
      }
  return y;
}

// PyTorch's adaptive average pool, bins written out from its definition.
inline Vec adaptive_avgpool(const layers::AdaptivePoolShape& s, const Vec& x) {
  Vec y(s.output_size());
  for (int c = 0; c < s.channels; ++c)
    for (int oy = 0; oy < s.out_height; ++oy)
      for (int ox = 0; ox < s.out_width; ++ox) {
        const int y0 = static_cast<int>(std::floor(double(oy) * s.in_height / s.out_height));
        const int y1 = static_cast<int>(std::ceil(double(oy + 1) * s.in_height / s.out_height));
        const int x0 = static_cast<int>(std::floor(double(ox) * s.in_width / s.out_width));
        const int x1 = static_cast<int>(std::ceil(double(ox + 1) * s.in_width / s.out_width));
        double sum = 0;
        for (int iy = y0; iy < y1; ++iy)
          for (int ix = x0; ix < x1; ++ix) sum += x[(c * s.in_height + iy) * s.in_width + ix];
        y[(c * s.out_height + oy) * s.out_width + ox] = sum / ((y1 - y0) * (x1 - x0));
      }
  return y;
}

// y[n, o] = b[o] + sum_i w[o, i] x[n, i]
inline Vec linear(int batch, int in, int out, const Vec& x, const Vec& w, const Vec& b) {
  Vec y(std::size_t(batch) * out);
  for (int n = 0; n < batch; ++n)
    for (int o = 0; o < out; ++o) {
      double sum = b[o];
      for (int i = 0; i < in; ++i) sum += w[std::size_t(o) * in + i] * x[std::size_t(n) * in + i];
      y[std::size_t(n) * out + o] = sum;
    }
  return y;
}

// What bf16 products multiply: x as float32, rounded to bfloat16 (nearest even, float32
// subnormals to zero, as the kernels' conversion instruction does).
inline double bf16_round(double x) {
  const float f = static_cast<float>(x);
  if (std::fpclassify(f) == FP_SUBNORMAL) return 0.0;
  return bf16_to_f32(f32_to_bf16(f));
}
// Applied to every operand of a product when the references model bf16 products; null: none.
using Rounding = double (*)(double);
inline Vec rounded(Vec v, Rounding round) {
  if (round != nullptr) {
    for (auto& x : v) x = round(x);
  }
  return v;
}

// Double copies of a parameter set, in tensor order.
struct Weights {
  std::vector<Vec> tensors;
  explicit Weights(const Parameters& p) {
    for (const auto& t : p.tensors()) tensors.push_back(to_double(t.data(), t.size()));
  }
};

inline Vec preprocess(const ImageView& image, const InputNormalization& n) {
  Vec x(std::size_t(image.channels) * image.height * image.width);
  for (int c = 0; c < image.channels; ++c)
    for (int y = 0; y < image.height; ++y)
      for (int xx = 0; xx < image.width; ++xx)
        x[(std::size_t(c) * image.height + y) * image.width + xx] =
            (image.data[image.stride() * y + xx * image.channels + c] / 255.0 - n.mean[c]) /
            n.std[c];
  return x;
}

// The branch of `a` on one preprocessed image (`round`: applied to the convolutions' operands).
inline Vec branch(const Architecture& a, const Weights& w, Vec x, Rounding round = nullptr) {
  static constexpr int kKernel[5] = {11, 5, 3, 3, 3}, kStride[5] = {4, 1, 1, 1, 1},
                       kPad[5] = {2, 2, 1, 1, 1};
  const auto ch = a.branch_channels();
  int c = a.input_channels(), side = a.input_size;
  for (int i = 0; i < 5; ++i) {
    const layers::ConvShape s{c, side, side, ch[i], kKernel[i], kStride[i], kPad[i]};
    x = relu(conv2d(s, rounded(x, round), rounded(w.tensors[2 * i], round), w.tensors[2 * i + 1]));
    c = ch[i];
    side = s.out_height();
    if (i == 0 || i == 1 || i == 4) {
      const layers::PoolShape p{c, side, side};
      x = maxpool(p, x);
      side = p.out_height();
    }
  }
  return adaptive_avgpool(layers::AdaptivePoolShape{c, side, side}, x);
}

// The whole Siamese network: features concatenated [current, target], then the head.
// `round`: applied to every product's operands (convolutions and the head's layers).
inline Vec network(const Architecture& a, const Weights& w, const Vec& current, const Vec& target,
                   Rounding round = nullptr) {
  Vec x = branch(a, w, current, round);
  const Vec t = branch(a, w, target, round);
  x.insert(x.end(), t.begin(), t.end());
  for (int l = 0; l < a.head_layers(); ++l) {
    x = linear(1, a.head_in(l), a.head_out(l), rounded(x, round),
               rounded(w.tensors[10 + 2 * l], round), w.tensors[10 + 2 * l + 1]);
    if (l + 1 < a.head_layers()) x = relu(x);
  }
  return x;
}

// Random 8-bit images, HWC.
inline std::vector<std::uint8_t> random_image(int side, int channels, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<std::uint8_t> data(std::size_t(side) * side * channels);
  for (auto& v : data) v = static_cast<std::uint8_t>(rng.below(256));
  return data;
}

// Largest |a - b| over the largest |b|.
inline double relative_error(const std::vector<float>& a, const Vec& b) {
  double err = 0, scale = 1e-12;
  for (std::size_t i = 0; i < b.size(); ++i) {
    err = std::max(err, std::abs(double(a[i]) - b[i]));
    scale = std::max(scale, std::abs(b[i]));
  }
  return err / scale;
}

// CHW values -> a zero-padded HWC map of rows x cols pixels, data starting at (pad, pad).
inline std::vector<float> to_padded_hwc(const Vec& chw, int channels, int height, int width, int pad,
                                 int rows, int cols) {
  std::vector<float> out(std::size_t(rows) * cols * channels, 0.0f);
  for (int c = 0; c < channels; ++c)
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        out[(std::size_t(y + pad) * cols + x + pad) * channels + c] =
            static_cast<float>(chw[(std::size_t(c) * height + y) * width + x]);
  return out;
}

// HWC (row stride `row` floats) -> CHW.
inline std::vector<float> to_chw(const std::vector<float>& hwc, int channels, int height, int width,
                          int row) {
  std::vector<float> out(std::size_t(channels) * height * width);
  for (int c = 0; c < channels; ++c)
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        out[(std::size_t(c) * height + y) * width + x] =
            hwc[std::size_t(y) * row + std::size_t(x) * channels + c];
  return out;
}

}  // namespace seegrasp::nn::reference
