// The channels-last kernels of the training branch against the naive double references, on every
// kernel copy this CPU runs: the weight gradient summed over two images' positions, the input
// gradient as a convolution of the zero-padded output gradient with the turned weights (how
// training_branch.cpp computes it), and the max pool with its argmax.
#include <gtest/gtest.h>

#include <cmath>

#include "kernel_table.hpp"
#include "reference.hpp"
#include "seegrasp/nn/kernels.hpp"

namespace seegrasp::nn {
namespace {

using reference::relative_error;
using reference::to_padded_hwc;
using reference::Vec;

class TrainingKernels : public ::testing::TestWithParam<KernelIsa> {
 protected:
  const detail::KernelTable& k() const { return *detail::kernel_table(GetParam()); }
};

// Tile edges: channel counts below, at and past one vector, kernels larger than a small map.
const layers::ConvShape kShapes[] = {
    {3, 27, 27, 19, 11, 4, 2},  // AlexNet conv1: stride 4, padding 2, odd channels
    {1, 23, 23, 16, 11, 4, 2},  // the quick preset's gray conv1: one vector of channels
    {5, 11, 11, 37, 5, 1, 2},   // conv2
    {7, 6, 6, 70, 3, 1, 1},     // conv3..5 on a small map
    {16, 5, 5, 48, 3, 1, 1},    // three vectors
    {1, 4, 4, 2, 5, 1, 2},      // kernel larger than the image
};

// Offsets of the implicit GEMMs, as training_branch.cpp builds them (HWC, row `row` floats).
std::vector<std::int32_t> depth_offsets(int kernel, int channels, int row) {
  std::vector<std::int32_t> out;
  for (int ky = 0; ky < kernel; ++ky)
    for (int kx = 0; kx < kernel; ++kx)
      for (int c = 0; c < channels; ++c) out.push_back(ky * row + kx * channels + c);
  return out;
}

TEST_P(TrainingKernels, WeightGradientSumsOverEveryImagesPositions) {
  for (const auto& s : kShapes) {
    const int images = 2, cout = s.out_channels, depth = s.patch_size(), p = s.positions();
    const int rows = s.in_height + 2 * s.padding, cols = s.in_width + 2 * s.padding;
    const int row = cols * s.in_channels;
    const std::size_t x_stride = std::size_t(rows) * row + 5, dy_stride = std::size_t(p) * cout + 3;
    std::vector<Vec> x(images), dy(images);
    std::vector<float> xs(images * x_stride), dys(images * dy_stride);
    std::vector<std::int32_t> p_in, p_dy;
    for (int g = 0; g < images; ++g) {
      x[g] = reference::random_vector(s.input_size(), 30 + g);
      dy[g] = reference::random_vector(s.output_size(), 40 + g);  // CHW
      const auto padded = to_padded_hwc(x[g], s.in_channels, s.in_height, s.in_width, s.padding,
                                        rows, cols);
      std::copy(padded.begin(), padded.end(), xs.begin() + g * x_stride);
      for (int q = 0; q < p; ++q) {
        const int oy = q / s.out_width(), ox = q % s.out_width();
        p_in.push_back(int(g * x_stride) + oy * s.stride * row + ox * s.stride * s.in_channels);
        p_dy.push_back(int(g * dy_stride) + q * cout);
        for (int co = 0; co < cout; ++co) dys[g * dy_stride + q * cout + co] = float(dy[g][co * p + q]);
      }
    }
    const auto k_offset = depth_offsets(s.kernel, s.in_channels, row);
    const detail::WeightGradient d{depth, images * p, cout, k_offset.data(), p_in.data(),
                                   p_dy.data()};
    const int ld = cout + 3;
    const auto start = reference::to_float(reference::random_vector(std::size_t(depth) * ld, 50));
    auto whole = start, parts = start;
    k().conv_weight_gradient(d, xs.data(), dys.data(), whole.data(), ld, 0, depth);
    const int cut = depth / 3 + 1;  // rows split at an odd place: the same sums, bit for bit
    k().conv_weight_gradient(d, xs.data(), dys.data(), parts.data(), ld, 0, cut);
    k().conv_weight_gradient(d, xs.data(), dys.data(), parts.data(), ld, cut, depth);
    EXPECT_EQ(whole, parts);
    // dW^T[(ky, kx, ci)][co] = start + sum over images and positions of x * dy.
    Vec expected(start.begin(), start.end());
    for (int g = 0; g < images; ++g)
      for (int co = 0; co < cout; ++co)
        for (int oy = 0; oy < s.out_height(); ++oy)
          for (int ox = 0; ox < s.out_width(); ++ox)
            for (int ky = 0; ky < s.kernel; ++ky)
              for (int kx = 0; kx < s.kernel; ++kx)
                for (int ci = 0; ci < s.in_channels; ++ci) {
                  const int iy = oy * s.stride - s.padding + ky, ix = ox * s.stride - s.padding + kx;
                  if (iy < 0 || iy >= s.in_height || ix < 0 || ix >= s.in_width) continue;
                  expected[((ky * s.kernel + kx) * s.in_channels + ci) * ld + co] +=
                      x[g][(ci * s.in_height + iy) * s.in_width + ix] *
                      dy[g][(co * s.out_height() + oy) * s.out_width() + ox];
                }
    EXPECT_LT(relative_error(whole, expected), 1e-5) << "in " << s.in_channels << "x" << s.in_height
                                                     << " kernel " << s.kernel << " out " << cout;
  }
}

TEST_P(TrainingKernels, InputGradientIsTheTurnedConvolutionOfThePaddedOutputGradient) {
  for (const auto& s : kShapes) {
    if (s.stride != 1 || 2 * s.padding != s.kernel - 1) continue;  // "same" convolutions only
    const int cin = s.in_channels, cout = s.out_channels, kk = s.kernel, h = s.in_height,
              w = s.in_width, pad = kk - 1 - s.padding;
    const auto weight = reference::random_vector(s.weight_size(), 60);
    const auto dy = reference::random_vector(s.output_size(), 61);  // CHW
    // Turned weights [cin][cout][k][k], each filter rotated by 180 degrees.
    std::vector<float> turned(s.weight_size());
    for (int co = 0; co < cout; ++co)
      for (int ci = 0; ci < cin; ++ci)
        for (int t = 0; t < kk * kk; ++t)
          turned[(ci * cout + co) * kk * kk + t] = float(weight[(co * cin + ci) * kk * kk + kk * kk - 1 - t]);
    std::vector<float> packed(k().conv_weights_floats(cin, kk * kk * cout));
    k().conv_pack_weights(cin, cout, kk, turned.data(), packed.data());
    const int rows = h + 2 * pad, cols = w + 2 * pad, row = cols * cout;
    const auto padded = to_padded_hwc(dy, cout, h, w, pad, rows, cols);
    const auto k_offset = depth_offsets(kk, cout, row);
    std::vector<std::int32_t> p_in(h * w), p_out(h * w);
    for (int q = 0; q < h * w; ++q) {
      p_in[q] = (q / w) * row + (q % w) * cout;
      p_out[q] = q * cin;
    }
    const detail::DirectConv d{kk * kk * cout, h * w, cin, k_offset.data(), p_in.data(),
                               p_out.data()};
    const std::vector<float> zero(cin + 16, 0.0f);
    std::vector<float> dx(std::size_t(h) * w * cin, NAN);
    k().conv_direct(d, packed.data(), zero.data(), padded.data(), dx.data(), 0, h * w, 0, cin,
                    false);
    // dx[ci][y][x] = sum of dy[co][oy][ox] W[co][ci][ky][kx] over y = oy - padding + ky, ...
    Vec expected(s.input_size(), 0.0);
    for (int co = 0; co < cout; ++co)
      for (int oy = 0; oy < h; ++oy)
        for (int ox = 0; ox < w; ++ox)
          for (int ky = 0; ky < kk; ++ky)
            for (int kx = 0; kx < kk; ++kx) {
              const int y = oy - s.padding + ky, x = ox - s.padding + kx;
              if (y < 0 || y >= h || x < 0 || x >= w) continue;
              for (int ci = 0; ci < cin; ++ci)
                expected[(ci * h + y) * w + x] +=
                    dy[(co * h + oy) * w + ox] * weight[((co * cin + ci) * kk + ky) * kk + kx];
            }
    EXPECT_LT(relative_error(reference::to_chw(dx, cin, h, w, w * cin), expected), 1e-5)
        << "in " << cin << "x" << h << " kernel " << kk << " out " << cout;
  }
}

TEST_P(TrainingKernels, MaxPoolKeepsTheWinningPixelByPyTorchsTieAndNaNRules) {
  const int channels = 37, height = 13, width = 11;
  const layers::PoolShape s{channels, height, width};
  auto x = reference::random_vector(s.input_size(), 70);
  // Channel 1: a tie between pixels (0, 0) and (0, 2) (the first wins); channel 0: a NaN at
  // (5, 4), in the windows of outputs (2, 1) and (2, 2) (it wins both).
  x[1 * height * width + 0] = x[1 * height * width + 2] = 5.0;
  x[5 * width + 4] = NAN;
  const int out_w = s.out_width(), out_h = s.out_height();
  const auto hwc = to_padded_hwc(x, channels, height, width, 0, height, width);
  std::vector<float> y(std::size_t(out_h) * out_w * channels, -1.0f);
  std::vector<std::int32_t> arg(y.size(), -1);
  const detail::PoolHwc p{channels, 3, 2, out_h, out_w, width * channels, out_w * channels};
  k().maxpool_hwc_argmax(p, width, hwc.data(), y.data(), arg.data());
  for (int c = 0; c < channels; ++c)
    for (int oy = 0; oy < out_h; ++oy)
      for (int ox = 0; ox < out_w; ++ox) {
        // The reference: strictly greater wins in row-major order, a NaN always wins.
        int best = (2 * oy) * width + 2 * ox;
        for (int ky = 0; ky < 3; ++ky)
          for (int kx = 0; kx < 3; ++kx) {
            const int at = (2 * oy + ky) * width + 2 * ox + kx;
            const double v = x[c * height * width + at], b = x[c * height * width + best];
            if (v > b || std::isnan(v)) best = at;
          }
        const std::size_t o = (std::size_t(oy) * out_w + ox) * channels + c;
        EXPECT_EQ(arg[o], best) << c << " " << oy << " " << ox;
        const float want = float(x[c * height * width + best]);
        EXPECT_TRUE(want == y[o] || (std::isnan(want) && std::isnan(y[o]))) << o;
      }
  EXPECT_EQ(arg[1], 0);  // channel 1, output (0, 0): the first of the tie
  EXPECT_TRUE(std::isnan(y[(2 * out_w + 1) * channels]));
}

std::string isa_name(const ::testing::TestParamInfo<KernelIsa>& info) {
  return std::string(kernel_isa_name(info.param));
}

INSTANTIATE_TEST_SUITE_P(EverySupportedCopy, TrainingKernels,
                         ::testing::ValuesIn(detail::supported_kernel_isas()), isa_name);

}  // namespace
}  // namespace seegrasp::nn
