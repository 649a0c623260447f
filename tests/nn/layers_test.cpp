// The matrix kernels (GEMM, GEMV), bfloat16 rounding, the adaptive average, the loss and dropout
// against naive double references on random input, and each backward pass against central
// finite differences of the reference forward (in double, so the only float error is the
// kernel's own).
#include "layers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "branch.hpp"
#include "reference.hpp"
#include "seegrasp/nn/half.hpp"

namespace seegrasp::nn {
namespace {

using reference::relative_error;
using reference::Vec;

double dot(const Vec& a, const Vec& b) {
  return std::inner_product(a.begin(), a.end(), b.begin(), 0.0);
}

// Central difference of f at x along coordinate i.
template <typename F>
double numeric_derivative(F&& f, Vec x, std::size_t i, double eps) {
  const double x0 = x[i];
  x[i] = x0 + eps;
  const double up = f(x);
  x[i] = x0 - eps;
  const double down = f(x);
  return (up - down) / (2 * eps);
}

TEST(Gemm, MatchesNaiveProductForEveryTransposition) {
  layers::Scratch scratch;
  for (const bool ta : {false, true}) {
    for (const bool tb : {false, true}) {
      for (const float beta : {0.0f, 1.0f, 0.5f}) {
        const int m = 37, n = 53, k = 70, lda = (ta ? m : k) + 3, ldb = (tb ? k : n) + 1,
                  ldc = n + 5;
        const auto a = reference::random_vector(std::size_t(lda) * (ta ? k : m), 1);
        const auto b = reference::random_vector(std::size_t(ldb) * (tb ? n : k), 2);
        const auto c0 = reference::random_vector(std::size_t(ldc) * m, 3);
        auto af = reference::to_float(a), bf = reference::to_float(b), cf = reference::to_float(c0);
        layers::gemm(ta, tb, m, n, k, 0.75f, af.data(), lda, bf.data(), ldb, beta, cf.data(), ldc,
                     scratch);
        double worst = 0;
        for (int i = 0; i < m; ++i)
          for (int j = 0; j < n; ++j) {
            double sum = 0;
            for (int p = 0; p < k; ++p) {
              sum += double(af[ta ? p * lda + i : i * lda + p]) *
                     double(bf[tb ? j * ldb + p : p * ldb + j]);
            }
            const double expected =
                beta * double(reference::to_float(c0)[i * ldc + j]) + 0.75 * sum;
            worst = std::max(worst, std::abs(expected - cf[i * ldc + j]));
          }
        EXPECT_LT(worst, 1e-4) << "trans_a " << ta << " trans_b " << tb << " beta " << beta;
        // Padding columns of C stay untouched.
        EXPECT_EQ(cf[n], reference::to_float(c0)[n]);
      }
    }
  }
}

TEST(Gemv, Float32AndBfloat16MatchNaiveProduct) {
  for (const int cols : {16, 37, 100}) {
    const int rows = 11, ld = cols + 7;
    const auto w = reference::random_vector(std::size_t(rows) * ld, 4);
    const auto x = reference::random_vector(cols, 5);
    const auto wf = reference::to_float(w), xf = reference::to_float(x);
    std::vector<std::uint16_t> wb(wf.size());
    for (std::size_t i = 0; i < wf.size(); ++i) wb[i] = f32_to_bf16(wf[i]);
    std::vector<float> y(rows, 1.0f), yb(rows, 0.0f);
    layers::gemv(rows, cols, wf.data(), ld, xf.data(), y.data(), /*accumulate=*/true);
    layers::gemv_bf16(rows, cols, wb.data(), ld, xf.data(), yb.data(), /*accumulate=*/false);
    for (int r = 0; r < rows; ++r) {
      double exact = 1.0, rounded = 0.0;
      for (int j = 0; j < cols; ++j) {
        exact += double(wf[r * ld + j]) * xf[j];
        rounded += double(bf16_to_f32(wb[r * ld + j])) * xf[j];
      }
      EXPECT_NEAR(y[r], exact, 1e-5) << "cols " << cols;
      EXPECT_NEAR(yb[r], rounded, 1e-5) << "cols " << cols;
    }
  }
}

TEST(Bfloat16, RoundsToNearestEvenAndKeepsNaN) {
  EXPECT_EQ(f32_to_bf16(1.0f), 0x3f80);
  EXPECT_EQ(bf16_to_f32(f32_to_bf16(1.0f + 0x1p-8f)), 1.0f);  // tie -> even
  EXPECT_EQ(bf16_to_f32(f32_to_bf16(1.0f + 0x1p-8f + 0x1p-20f)), 1.0f + 0x1p-7f);
  EXPECT_TRUE(std::isnan(bf16_to_f32(f32_to_bf16(NAN))));
}

TEST(AdaptiveAvgPool2d, BinsFollowPyTorchIncludingUpsampling) {
  // in 13 -> out 6: [0,3) [2,5) [4,7) [6,9) [8,11) [10,13)
  const int begin13[6] = {0, 2, 4, 6, 8, 10}, end13[6] = {3, 5, 7, 9, 11, 13};
  // in 2 -> out 6: [0,1) x3, [1,2) x3 (upsampling repeats inputs)
  const int begin2[6] = {0, 0, 0, 1, 1, 1}, end2[6] = {1, 1, 1, 2, 2, 2};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(layers::adaptive_bin_begin(i, 13, 6), begin13[i]);
    EXPECT_EQ(layers::adaptive_bin_end(i, 13, 6), end13[i]);
    EXPECT_EQ(layers::adaptive_bin_begin(i, 2, 6), begin2[i]);
    EXPECT_EQ(layers::adaptive_bin_end(i, 2, 6), end2[i]);
    EXPECT_EQ(layers::adaptive_bin_begin(i, 1, 6), 0);
    EXPECT_EQ(layers::adaptive_bin_end(i, 1, 6), 1);
  }
}

// The branch's adaptive average (channels-last input, planar features) and its adjoint.
TEST(AdaptiveAvgPool2d, ForwardAndBackwardMatchReferenceForSmallAndLargeMaps) {
  for (const int side : {1, 2, 5, 6, 13}) {
    const layers::AdaptivePoolShape s{3, side, side + 1};
    const auto x = reference::random_vector(s.input_size(), 18);  // CHW
    const auto r = reference::random_vector(s.output_size(), 19);
    const auto xf = reference::to_float(x), rf = reference::to_float(r);
    const int row = s.in_width * s.channels;
    const auto hwc = reference::to_padded_hwc(reference::to_double(xf.data(), xf.size()),
                                              s.channels, s.in_height, s.in_width, 0,
                                              s.in_height, s.in_width);
    std::vector<float> y(s.output_size()), dx(x.size());
    detail::adaptive_average_hwc(s, hwc.data(), row, y.data(), 0, s.channels);
    EXPECT_LT(relative_error(
                  y, reference::adaptive_avgpool(s, reference::to_double(xf.data(), xf.size()))),
              1e-6);
    detail::adaptive_average_hwc_backward(s, rf.data(), dx.data());
    Vec n(x.size());
    for (std::size_t i = 0; i < x.size(); ++i)
      n[i] = numeric_derivative(
          [&](const Vec& v) { return dot(r, reference::adaptive_avgpool(s, v)); }, x, i, 1e-4);
    EXPECT_LT(relative_error(reference::to_chw(dx, s.channels, s.in_height, s.in_width, row), n),
              1e-6)
        << "side " << side;
  }
}

TEST(MseLoss, MatchesMeanSquaredErrorAndItsDerivative) {
  const auto y = reference::random_vector(12, 26), t = reference::random_vector(12, 27);
  const auto yf = reference::to_float(y), tf = reference::to_float(t);
  std::vector<float> dy(12);
  const double loss = layers::mse_loss(yf, tf, dy);
  const auto mse = [&](const Vec& v) {
    double s = 0;
    for (std::size_t i = 0; i < v.size(); ++i) s += (v[i] - tf[i]) * (v[i] - tf[i]);
    return s / double(v.size());
  };
  const auto yd = reference::to_double(yf.data(), yf.size());
  EXPECT_NEAR(loss, mse(yd), 1e-12);
  Vec n(12);
  for (int i = 0; i < 12; ++i) n[i] = numeric_derivative(mse, yd, i, 1e-5);
  EXPECT_LT(relative_error(dy, n), 1e-6);
}

TEST(Dropout, MaskKeepsTheExpectationAndIsSeeded) {
  std::vector<float> a(20000), b(20000);
  Rng r1(5), r2(5);
  layers::dropout_mask(0.25f, r1, a);
  layers::dropout_mask(0.25f, r2, b);
  EXPECT_EQ(a, b);
  const double mean = std::accumulate(a.begin(), a.end(), 0.0) / a.size();
  EXPECT_NEAR(mean, 1.0, 0.03);
  const auto zeros = std::count(a.begin(), a.end(), 0.0f);
  EXPECT_NEAR(double(zeros) / a.size(), 0.25, 0.02);
  for (const float m : a) EXPECT_TRUE(m == 0.0f || std::abs(m - 1.0f / 0.75f) < 1e-6f);
  layers::dropout_mask(0.0f, r1, a);
  EXPECT_TRUE(std::all_of(a.begin(), a.end(), [](float m) { return m == 1.0f; }));
}

}  // namespace
}  // namespace seegrasp::nn
