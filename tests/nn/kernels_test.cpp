// Every copy of the vector kernels this CPU can run (baseline, AVX2, AVX-512) against the naive
// double references, on shapes that cross their register tiles and blocks at odd places, with
// the work split the way the sessions split it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "kernel_table.hpp"
#include "reference.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/half.hpp"
#include "seegrasp/nn/kernels.hpp"
#include "winograd.hpp"

namespace seegrasp::nn {
namespace {

using reference::relative_error;
using reference::to_chw;
using reference::to_padded_hwc;
using reference::Vec;

class Kernels : public ::testing::TestWithParam<KernelIsa> {
 protected:
  const detail::KernelTable& k() const { return *detail::kernel_table(GetParam()); }
};

TEST_P(Kernels, GemmMatchesNaiveProductForEveryTransposition) {
  // The small shape exercises every transposition and beta; the large one every block edge
  // (k, rows and columns each past one packed block).
  struct Shape {
    int m, n, k;
  };
  for (const Shape s : {Shape{37, 53, 70}, Shape{133, 2050, 300}}) {
    for (const bool ta : {false, true}) {
      for (const bool tb : {false, true}) {
        for (const float beta : {0.0f, 1.0f, 0.5f}) {
          if (s.m > 100 && (ta != tb || beta != 0.5f)) continue;
          const int lda = (ta ? s.m : s.k) + 3, ldb = (tb ? s.k : s.n) + 1, ldc = s.n + 5;
          const auto a = reference::to_float(
              reference::random_vector(std::size_t(lda) * (ta ? s.k : s.m), 1));
          const auto b = reference::to_float(
              reference::random_vector(std::size_t(ldb) * (tb ? s.n : s.k), 2));
          const auto c0 = reference::to_float(reference::random_vector(std::size_t(ldc) * s.m, 3));
          auto c = c0;
          std::vector<float> workspace(k().gemm_workspace(s.m, s.n, s.k));
          k().gemm(ta, tb, s.m, s.n, s.k, 0.75f, a.data(), lda, b.data(), ldb, beta, c.data(), ldc,
                   workspace.data());
          double worst = 0;
          for (int i = 0; i < s.m; ++i)
            for (int j = 0; j < s.n; ++j) {
              double sum = 0;
              for (int p = 0; p < s.k; ++p)
                sum += double(a[ta ? p * lda + i : i * lda + p]) *
                       double(b[tb ? j * ldb + p : p * ldb + j]);
              const double expected = beta * double(c0[i * ldc + j]) + 0.75 * sum;
              worst = std::max(worst, std::abs(expected - c[i * ldc + j]));
            }
          EXPECT_LT(worst, 1e-4 * std::sqrt(s.k / 70.0))
              << s.m << "x" << s.n << "x" << s.k << " trans_a " << ta << " trans_b " << tb
              << " beta " << beta;
          EXPECT_EQ(c[s.n], c0[s.n]);  // padding columns of C stay untouched
        }
      }
    }
  }
}

TEST_P(Kernels, GemvInEveryPrecisionMatchesNaiveProduct) {
  for (const int cols : {16, 37, 100, 1001}) {
    const int rows = 11, ld = cols + 7;
    const auto wf = reference::to_float(reference::random_vector(std::size_t(rows) * ld, 4));
    const auto x = reference::to_float(reference::random_vector(cols, 5));
    std::vector<std::uint16_t> wb(wf.size());
    for (std::size_t i = 0; i < wf.size(); ++i) wb[i] = f32_to_bf16(wf[i]);
    std::vector<std::int8_t> wq(std::size_t(rows) * cols);
    std::vector<float> scale(rows);
    layers::quantize_rows_int8(rows, cols, wf.data(), ld, wq.data(), scale.data());
    std::vector<float> y(rows, 1.0f), yb(rows, 0.0f), yq(rows, 2.0f);
    k().gemv_f32(rows, cols, wf.data(), ld, x.data(), y.data(), /*accumulate=*/true);
    k().gemv_bf16(rows, cols, wb.data(), ld, x.data(), yb.data(), /*accumulate=*/false);
    k().gemv_s8(rows, cols, wq.data(), cols, scale.data(), x.data(), yq.data(), true);
    for (int r = 0; r < rows; ++r) {
      double exact = 1.0, rounded = 0.0, quantised = 0.0, largest = 0.0;
      for (int j = 0; j < cols; ++j) {
        exact += double(wf[r * ld + j]) * x[j];
        rounded += double(bf16_to_f32(wb[r * ld + j])) * x[j];
        quantised += double(wq[std::size_t(r) * cols + j]) * x[j];
        largest = std::max(largest, double(std::abs(wf[r * ld + j])));
      }
      EXPECT_NEAR(y[r], exact, 1e-5 * std::sqrt(cols)) << "cols " << cols;
      EXPECT_NEAR(yb[r], rounded, 1e-5 * std::sqrt(cols)) << "cols " << cols;
      EXPECT_NEAR(yq[r], 2.0 + quantised * scale[r], 1e-5 * std::sqrt(cols)) << "cols " << cols;
      // The quantisation itself: scale = max |w| / 127, every weight within half a step.
      EXPECT_FLOAT_EQ(scale[r], static_cast<float>(largest / 127.0));
      for (int j = 0; j < cols; ++j) {
        EXPECT_LE(std::abs(wq[std::size_t(r) * cols + j] * double(scale[r]) - wf[r * ld + j]),
                  0.5001 * scale[r]);
      }
    }
  }
}

TEST(Quantisation, AllZeroRowGetsUnitScale) {
  const float w[4] = {0, 0, 0, 0};
  std::int8_t q[4];
  float scale = 0;
  layers::quantize_rows_int8(1, 4, w, 4, q, &scale);
  EXPECT_EQ(scale, 1.0f);
  EXPECT_EQ(q[0], 0);
}

const layers::ConvShape kConvShapes[] = {
    {3, 27, 27, 19, 11, 4, 2},  // AlexNet conv1: stride 4, padding 2, odd channel counts
    {5, 11, 11, 37, 5, 1, 2},   // conv2
    {7, 6, 6, 70, 3, 1, 1},     // conv3..5 on a small map
    {2, 7, 6, 3, 3, 2, 0},      // non-square, stride 2, no padding
    {1, 4, 4, 2, 5, 1, 2},      // kernel larger than the image
};

TEST_P(Kernels, ChannelsLastDirectConvolutionMatchesNaive) {
  for (const auto& s : kConvShapes) {
    const auto x = reference::random_vector(s.input_size(), 6);
    const auto w = reference::random_vector(s.weight_size(), 7);
    const auto b = reference::random_vector(s.out_channels, 8);
    const auto expected = reference::relu(reference::conv2d(s, x, w, b));
    const int rows = s.in_height + 2 * s.padding, cols = s.in_width + 2 * s.padding;
    const auto input = to_padded_hwc(x, s.in_channels, s.in_height, s.in_width, s.padding, rows,
                                     cols);
    const auto wf = reference::to_float(w), bf = reference::to_float(b);
    std::vector<float> packed(k().conv_weights_floats(s.out_channels, s.patch_size()));
    k().conv_pack_weights(s.out_channels, s.in_channels, s.kernel, wf.data(), packed.data());
    const int row = cols * s.in_channels, oc = s.out_channels;
    std::vector<std::int32_t> k_offset(s.patch_size()), p_in(s.positions()), p_out(s.positions());
    for (int ky = 0; ky < s.kernel; ++ky)
      for (int kx = 0; kx < s.kernel; ++kx)
        for (int c = 0; c < s.in_channels; ++c)
          k_offset[(ky * s.kernel + kx) * s.in_channels + c] = ky * row + kx * s.in_channels + c;
    for (int p = 0; p < s.positions(); ++p) {
      const int oy = p / s.out_width(), ox = p % s.out_width();
      p_in[p] = oy * s.stride * row + ox * s.stride * s.in_channels;
      p_out[p] = p * oc;
    }
    const detail::DirectConv d{s.patch_size(), s.positions(), oc, k_offset.data(), p_in.data(),
                               p_out.data()};
    // Whole, split by positions at an odd place, split by channels at a vector boundary.
    const int p_cut = s.positions() / 3 + 1, o_cut = std::min(oc, k().lanes);
    for (int split = 0; split < 3; ++split) {
      std::vector<float> y(s.output_size(), NAN);
      if (split == 0) {
        k().conv_direct(d, packed.data(), bf.data(), input.data(), y.data(), 0, s.positions(), 0,
                        oc, true);
      } else if (split == 1) {
        k().conv_direct(d, packed.data(), bf.data(), input.data(), y.data(), 0, p_cut, 0, oc,
                        true);
        k().conv_direct(d, packed.data(), bf.data(), input.data(), y.data(), p_cut,
                        s.positions(), 0, oc, true);
      } else {
        k().conv_direct(d, packed.data(), bf.data(), input.data(), y.data(), 0, s.positions(), 0,
                        o_cut, true);
        k().conv_direct(d, packed.data(), bf.data(), input.data(), y.data(), 0, s.positions(),
                        o_cut, oc, true);
      }
      const auto chw = to_chw(y, oc, s.out_height(), s.out_width(), s.out_width() * oc);
      EXPECT_LT(relative_error(chw, expected), 1e-5)
          << "in " << s.in_channels << "x" << s.in_height << " kernel " << s.kernel << " split "
          << split;
    }
  }
}

TEST_P(Kernels, WinogradMatchesNaiveConvolutionForEveryTileSize) {
  struct Case {
    int m, r, cin, cout, height, width;
    double tolerance;  // relative; larger tiles round more (bigger transform entries)
  };
  const Case cases[] = {
      {2, 3, 7, 19, 13, 13, 1e-5}, {4, 3, 19, 37, 13, 13, 1e-5}, {4, 3, 5, 16, 7, 9, 1e-5},
      {4, 3, 3, 4, 1, 1, 1e-5},    {3, 5, 9, 40, 27, 27, 2e-5},  {2, 5, 4, 6, 11, 8, 1e-5},
      {6, 3, 6, 17, 13, 13, 2e-5},
  };
  for (const Case& c : cases) {
    const int pad = (c.r - 1) / 2;
    const layers::ConvShape s{c.cin, c.height, c.width, c.cout, c.r, 1, pad};
    const auto x = reference::random_vector(s.input_size(), 9);
    const auto w = reference::random_vector(s.weight_size(), 10);
    const auto b = reference::random_vector(c.cout, 11);
    const auto expected = reference::relu(reference::conv2d(s, x, w, b));
    const auto mats = detail::winograd_matrices(c.m, c.r);
    detail::WinogradGeometry g;
    g.m = c.m;
    g.r = c.r;
    g.alpha = mats.alpha;
    g.bt = mats.bt.data();
    g.g = mats.g.data();
    g.at = mats.at.data();
    g.in_channels = c.cin;
    g.out_channels = c.cout;
    g.height = c.height;
    g.width = c.width;
    g.lanes = k().lanes;
    g.tiles_y = (c.height + c.m - 1) / c.m;
    g.tiles_x = (c.width + c.m - 1) / c.m;
    g.tiles = g.tiles_y * g.tiles_x;
    g.tile_stride = (g.tiles + k().wino_rows - 1) / k().wino_rows * k().wino_rows;
    const int rows = g.tiles_y * c.m + c.r - 1, cols = g.tiles_x * c.m + c.r - 1;
    g.in_row = cols * c.cin;
    // The output goes into a padded map (as the sessions' next layer reads it): border 1.
    const int out_cols = c.width + 2;
    g.out_row = out_cols * c.cout;
    const auto input = to_padded_hwc(x, c.cin, c.height, c.width, pad, rows, cols);
    const auto wf = reference::to_float(w), bf = reference::to_float(b);
    std::vector<float> u(k().winograd_weights_floats(g));
    k().winograd_pack_weights(g, wf.data(), u.data());
    const std::size_t a2 = std::size_t(g.alpha) * g.alpha;
    std::vector<float> v(a2 * g.tile_stride * c.cin, NAN);
    std::vector<float> m(a2 * g.tile_stride * g.out_channels_padded());
    std::vector<float> out(std::size_t(c.height + 2) * g.out_row, 0.0f);
    // Tiles split at an odd place, channels at a panel boundary, as the sessions' threads do.
    const int t_cut = g.tile_stride / 2 + 1;
    k().winograd_input(g, input.data(), 0, t_cut, v.data());
    k().winograd_input(g, input.data(), t_cut, g.tile_stride, v.data());
    const int o_cut = std::min(c.cout, k().wino_cols);
    float* origin = out.data() + g.out_row + c.cout;
    for (const auto& [o0, o1] : {std::pair{0, o_cut}, std::pair{o_cut, c.cout}}) {
      if (o0 >= o1) continue;
      k().winograd_multiply(g, v.data(), u.data(), m.data(), o0, o1);
      k().winograd_output(g, m.data(), bf.data(), origin, o0, o1, true);
    }
    std::vector<float> interior(std::size_t(c.height) * g.out_row);
    for (int yy = 0; yy < c.height; ++yy)
      std::copy_n(origin + std::size_t(yy) * g.out_row, std::size_t(c.width) * c.cout,
                  interior.begin() + std::size_t(yy) * g.out_row);
    const double err = relative_error(to_chw(interior, c.cout, c.height, c.width, g.out_row), expected);
    EXPECT_LT(err, c.tolerance)
        << "F(" << c.m << "," << c.r << ") " << c.cin << "->" << c.cout << " on " << c.height
        << "x" << c.width;
    // The border of the output map is never written.
    for (int xx = 0; xx < out_cols * c.cout; ++xx) ASSERT_EQ(out[xx], 0.0f);
    for (int yy = 0; yy < c.height + 2; ++yy) ASSERT_EQ(out[std::size_t(yy) * g.out_row], 0.0f);
  }
}

TEST_P(Kernels, ChannelsLastMaxPoolMatchesNaiveAndNaNWins) {
  const int channels = 37, height = 13, width = 11;
  const layers::PoolShape s{channels, height, width};
  auto x = reference::random_vector(s.input_size(), 12);
  auto expected = reference::maxpool(s, x);
  // A NaN at channel 0, pixel (5, 4): the windows of outputs (2, 1) and (2, 2) hold it.
  x[5 * width + 4] = NAN;
  const int out_w = s.out_width(), out_h = s.out_height();
  expected[2 * out_w + 1] = expected[2 * out_w + 2] = NAN;
  const auto hwc = to_padded_hwc(x, channels, height, width, 0, height, width);
  std::vector<float> y(std::size_t(out_h) * out_w * channels, -1.0f);
  const detail::PoolHwc p{channels, 3, 2, out_h, out_w, width * channels, out_w * channels};
  const int cut = k().lanes;
  k().maxpool_hwc(p, hwc.data(), y.data(), 0, cut);
  k().maxpool_hwc(p, hwc.data(), y.data(), cut, channels);
  const auto chw = to_chw(y, channels, out_h, out_w, out_w * channels);
  int nans = 0;
  for (std::size_t i = 0; i < chw.size(); ++i) {
    if (std::isnan(expected[i]) || std::isnan(chw[i])) {
      EXPECT_TRUE(std::isnan(chw[i]) && std::isnan(expected[i])) << i;
      ++nans;
    } else {
      EXPECT_EQ(chw[i], static_cast<float>(expected[i])) << i;
    }
  }
  EXPECT_EQ(nans, 2);
}

std::string isa_name(const ::testing::TestParamInfo<KernelIsa>& info) {
  return std::string(kernel_isa_name(info.param));
}

INSTANTIATE_TEST_SUITE_P(EverySupportedCopy, Kernels,
                         ::testing::ValuesIn(detail::supported_kernel_isas()), isa_name);

TEST(KernelIsa, TheWidestSupportedCopyIsUsedAndNamed) {
  const auto isas = detail::supported_kernel_isas();
  ASSERT_FALSE(isas.empty());
  EXPECT_EQ(isas.front(), KernelIsa::Baseline);
  if (std::getenv("SEEGRASP_KERNELS") == nullptr) {
    EXPECT_EQ(kernel_isa(), isas.back());
  }
  EXPECT_EQ(detail::kernel_isa_supported(KernelIsa::Avx512), cpu_features().avx512);
  EXPECT_NE(kernel_report().find(std::string(kernel_isa_name(kernel_isa()))), std::string::npos);
  const KernelIsa before = kernel_isa();
  detail::set_kernel_isa(KernelIsa::Baseline);
  EXPECT_EQ(kernel_isa(), KernelIsa::Baseline);
  EXPECT_EQ(detail::active_kernels().isa, KernelIsa::Baseline);
  detail::set_kernel_isa(before);
  if (!detail::kernel_isa_supported(KernelIsa::Avx512)) {
    EXPECT_THROW(detail::set_kernel_isa(KernelIsa::Avx512), ConfigError);
  }
}

}  // namespace
}  // namespace seegrasp::nn
