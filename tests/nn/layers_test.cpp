// Each optimised kernel against its naive double reference on random input, and each backward
// pass against central finite differences of the reference forward (in double, so the only
// float error is the kernel's own).
#include "layers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "reference.hpp"
#include "seegrasp/nn/half.hpp"

namespace seegrasp::nn {
namespace {

using reference::Vec;

// max |a - b| / max(max |b|, tiny): a scale-free error.
double relative_error(const float* a, const Vec& b) {
  double err = 0, scale = 1e-12;
  for (std::size_t i = 0; i < b.size(); ++i) {
    err = std::max(err, std::abs(double(a[i]) - b[i]));
    scale = std::max(scale, std::abs(b[i]));
  }
  return err / scale;
}
double relative_error(const std::vector<float>& a, const Vec& b) {
  return relative_error(a.data(), b);
}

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

const layers::ConvShape kConvShapes[] = {
    {3, 23, 23, 5, 11, 4, 2},  // AlexNet conv1 (stride 4, padding 2)
    {4, 9, 9, 6, 5, 1, 2},     // conv2
    {6, 5, 5, 7, 3, 1, 1},     // conv3..5
    {2, 7, 6, 3, 3, 2, 0},     // non-square, stride 2, no padding
    {1, 4, 4, 2, 5, 1, 2},     // kernel larger than the image
};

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

TEST(Conv2d, ForwardMatchesNaiveConvolutionOnEveryShape) {
  layers::Scratch scratch;
  for (const auto& s : kConvShapes) {
    const auto x = reference::random_vector(s.input_size(), 6);
    const auto w = reference::random_vector(s.weight_size(), 7);
    const auto b = reference::random_vector(s.out_channels, 8);
    const auto expected = reference::conv2d(s, x, w, b);
    const auto xf = reference::to_float(x), wf = reference::to_float(w),
               bf = reference::to_float(b);
    std::vector<float> y(s.output_size(), NAN);
    layers::conv2d_forward(s, xf.data(), wf.data(), bf.data(), y.data(), scratch);
    EXPECT_LT(relative_error(y, expected), 1e-5) << "in " << s.in_channels << "x" << s.in_height;
    // Split positions (as the tick's threads do) give the same result; with ReLU.
    std::vector<float> split(s.output_size(), NAN);
    const int p = s.positions();
    for (const int cut : {0, p / 3, p / 2 + 1, p}) {
      layers::conv2d_forward(s, xf.data(), wf.data(), bf.data(), split.data(), scratch, true, 0,
                             cut);
      layers::conv2d_forward(s, xf.data(), wf.data(), bf.data(), split.data(), scratch, true, cut,
                             p);
      EXPECT_LT(relative_error(split, reference::relu(expected)), 1e-5);
    }
  }
}

TEST(Conv2d, Im2colAndCol2imAreAdjoint) {
  for (const auto& s : kConvShapes) {
    const auto x = reference::random_vector(s.input_size(), 9);
    const auto c = reference::random_vector(std::size_t(s.patch_size()) * s.positions(), 10);
    const auto xf = reference::to_float(x), cf = reference::to_float(c);
    std::vector<float> col(c.size()), back(x.size());
    layers::im2col(s, xf.data(), col.data(), 0, s.positions());
    layers::col2im(s, cf.data(), back.data());
    double lhs = 0, rhs = 0;
    for (std::size_t i = 0; i < c.size(); ++i) lhs += double(col[i]) * cf[i];
    for (std::size_t i = 0; i < x.size(); ++i) rhs += double(back[i]) * xf[i];
    EXPECT_NEAR(lhs, rhs, 1e-4 * (1 + std::abs(lhs)));
  }
}

TEST(Conv2d, BackwardMatchesFiniteDifferences) {
  layers::Scratch scratch;
  for (const auto& s : kConvShapes) {
    const auto x = reference::random_vector(s.input_size(), 11);
    const auto w = reference::random_vector(s.weight_size(), 12);
    const auto b = reference::random_vector(s.out_channels, 13);
    const auto r = reference::random_vector(s.output_size(), 14);  // L = <r, y>
    const auto xf = reference::to_float(x), wf = reference::to_float(w),
               rf = reference::to_float(r);
    std::vector<float> dw(w.size(), 0.5f), db(b.size(), 0.25f), dx(x.size(), NAN);
    layers::conv2d_backward(s, xf.data(), wf.data(), rf.data(), dw.data(), db.data(), dx.data(),
                            scratch);
    // Gradients accumulate into dw/db: subtract the starting values.
    for (auto& v : dw) v -= 0.5f;
    for (auto& v : db) v -= 0.25f;
    const auto wd = reference::to_double(wf.data(), wf.size());
    const auto xd = reference::to_double(xf.data(), xf.size());
    Vec nx(x.size()), nw(w.size()), nb(b.size());
    for (std::size_t i = 0; i < x.size(); ++i)
      nx[i] = numeric_derivative(
          [&](const Vec& v) { return dot(r, reference::conv2d(s, v, wd, b)); }, xd, i, 1e-4);
    for (std::size_t i = 0; i < w.size(); ++i)
      nw[i] = numeric_derivative(
          [&](const Vec& v) { return dot(r, reference::conv2d(s, xd, v, b)); }, wd, i, 1e-4);
    for (std::size_t i = 0; i < b.size(); ++i)
      nb[i] = numeric_derivative(
          [&](const Vec& v) { return dot(r, reference::conv2d(s, xd, wd, v)); }, b, i, 1e-4);
    EXPECT_LT(relative_error(dx, nx), 1e-5);
    EXPECT_LT(relative_error(dw, nw), 1e-5);
    EXPECT_LT(relative_error(db, nb), 1e-5);
  }
}

TEST(Conv2d, SeveralImagesInOneGemmMatchOneAtATime) {
  layers::Scratch scratch;
  for (const auto& s : kConvShapes) {
    constexpr int kImages = 3;
    std::vector<std::vector<float>> x, dy, y(kImages, std::vector<float>(s.output_size())),
        dx(kImages, std::vector<float>(s.input_size()));
    for (int g = 0; g < kImages; ++g) {
      x.push_back(reference::to_float(reference::random_vector(s.input_size(), 30 + g)));
      dy.push_back(reference::to_float(reference::random_vector(s.output_size(), 40 + g)));
    }
    const auto w = reference::to_float(reference::random_vector(s.weight_size(), 50));
    const auto b = reference::to_float(reference::random_vector(s.out_channels, 51));
    const float* xs[kImages] = {x[0].data(), x[1].data(), x[2].data()};
    const float* dys[kImages] = {dy[0].data(), dy[1].data(), dy[2].data()};
    float* ys[kImages] = {y[0].data(), y[1].data(), y[2].data()};
    float* dxs[kImages] = {dx[0].data(), dx[1].data(), dx[2].data()};
    layers::conv2d_forward_images(s, kImages, xs, w.data(), b.data(), ys, scratch, true);
    std::vector<float> dw(w.size(), 0.0f), db(b.size(), 0.0f), dw1(w.size(), 0.0f),
        db1(b.size(), 0.0f), one(s.output_size()), dx1(s.input_size());
    layers::conv2d_backward_images(s, kImages, xs, w.data(), dys, dw.data(), db.data(), dxs,
                                   scratch);
    for (int g = 0; g < kImages; ++g) {
      layers::conv2d_forward(s, xs[g], w.data(), b.data(), one.data(), scratch, true);
      EXPECT_LT(relative_error(y[g], reference::to_double(one.data(), one.size())), 1e-6);
      layers::conv2d_backward(s, xs[g], w.data(), dys[g], dw1.data(), db1.data(), dx1.data(),
                              scratch);
      EXPECT_LT(relative_error(dx[g], reference::to_double(dx1.data(), dx1.size())), 1e-6);
    }
    EXPECT_LT(relative_error(dw, reference::to_double(dw1.data(), dw1.size())), 1e-5);
    EXPECT_LT(relative_error(db, reference::to_double(db1.data(), db1.size())), 1e-5);
  }
}

TEST(MaxPool2d, ForwardMatchesNaiveAndSplitsByChannel) {
  const layers::PoolShape s{4, 13, 11};
  const auto x = reference::random_vector(s.input_size(), 15);
  const auto xf = reference::to_float(x);
  std::vector<float> y(s.output_size());
  std::vector<std::int32_t> arg(s.output_size());
  layers::maxpool_forward(s, xf.data(), y.data(), arg.data(), 0, 1);
  layers::maxpool_forward(s, xf.data(), y.data(), arg.data(), 1, -1);
  EXPECT_EQ(s.out_height(), 6);  // floor mode: (13 - 3) / 2 + 1
  EXPECT_EQ(s.out_width(), 5);
  EXPECT_LT(relative_error(y, reference::maxpool(s, reference::to_double(xf.data(), xf.size()))),
            1e-7);
}

TEST(MaxPool2d, TiesGoToTheFirstWindowElementAndNaNWins) {
  const layers::PoolShape s{1, 3, 3};
  float x[9] = {1, 5, 5, 0, 5, 2, 0, 0, 0};
  float y;
  std::int32_t arg;
  layers::maxpool_forward(s, x, &y, &arg);
  EXPECT_EQ(y, 5.0f);
  EXPECT_EQ(arg, 1);
  x[7] = NAN;
  layers::maxpool_forward(s, x, &y, &arg);
  EXPECT_TRUE(std::isnan(y));
  EXPECT_EQ(arg, 7);
}

TEST(MaxPool2d, BackwardMatchesFiniteDifferencesAwayFromTies) {
  const layers::PoolShape s{2, 9, 8};
  // Distinct values 0.01 apart, shuffled: a 1e-4 step never changes a window's winner.
  Vec x(s.input_size());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = 0.01 * double(i);
  Rng rng(16);
  for (std::size_t i = x.size() - 1; i > 0; --i) std::swap(x[i], x[rng.below(i + 1)]);
  const auto r = reference::random_vector(s.output_size(), 17);
  const auto xf = reference::to_float(x), rf = reference::to_float(r);
  std::vector<float> y(s.output_size()), dx(x.size());
  std::vector<std::int32_t> arg(s.output_size());
  layers::maxpool_forward(s, xf.data(), y.data(), arg.data());
  layers::maxpool_backward(s, rf.data(), arg.data(), dx.data());
  Vec n(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    n[i] = numeric_derivative([&](const Vec& v) { return dot(r, reference::maxpool(s, v)); }, x, i,
                              1e-4);
  EXPECT_LT(relative_error(dx, n), 1e-6);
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

TEST(AdaptiveAvgPool2d, ForwardAndBackwardMatchReferenceForSmallAndLargeMaps) {
  for (const int side : {1, 2, 5, 6, 13}) {
    const layers::AdaptivePoolShape s{3, side, side + 1};
    const auto x = reference::random_vector(s.input_size(), 18);
    const auto r = reference::random_vector(s.output_size(), 19);
    const auto xf = reference::to_float(x), rf = reference::to_float(r);
    std::vector<float> y(s.output_size()), dx(x.size());
    layers::adaptive_avgpool_forward(s, xf.data(), y.data());
    EXPECT_LT(relative_error(
                  y, reference::adaptive_avgpool(s, reference::to_double(xf.data(), xf.size()))),
              1e-6);
    layers::adaptive_avgpool_backward(s, rf.data(), dx.data());
    Vec n(x.size());
    for (std::size_t i = 0; i < x.size(); ++i)
      n[i] = numeric_derivative(
          [&](const Vec& v) { return dot(r, reference::adaptive_avgpool(s, v)); }, x, i, 1e-4);
    EXPECT_LT(relative_error(dx, n), 1e-6) << "side " << side;
  }
}

TEST(Relu, BackwardMatchesFiniteDifferencesAwayFromZero) {
  // Inputs at least 0.05 from the kink; the step is 1e-4.
  auto x = reference::random_vector(200, 20);
  for (auto& v : x) v = v >= 0 ? v + 0.05 : v - 0.05;
  const auto r = reference::random_vector(x.size(), 21);
  const auto xf = reference::to_float(x);
  std::vector<float> y(x.size()), dy = reference::to_float(r);
  layers::relu_forward(xf, y);
  layers::relu_backward(y, dy);
  Vec n(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    n[i] = numeric_derivative([&](const Vec& v) { return dot(r, reference::relu(v)); }, x, i, 1e-4);
  EXPECT_LT(relative_error(dy, n), 1e-6);
}

TEST(Linear, ForwardAndBackwardMatchReferenceAndFiniteDifferences) {
  layers::Scratch scratch;
  const int batch = 5, in = 23, out = 9;
  const auto x = reference::random_vector(std::size_t(batch) * in, 22);
  const auto w = reference::random_vector(std::size_t(out) * in, 23);
  const auto b = reference::random_vector(out, 24);
  const auto r = reference::random_vector(std::size_t(batch) * out, 25);
  const auto xf = reference::to_float(x), wf = reference::to_float(w), bf = reference::to_float(b),
             rf = reference::to_float(r);
  const auto xd = reference::to_double(xf.data(), xf.size()),
             wd = reference::to_double(wf.data(), wf.size());
  std::vector<float> y(std::size_t(batch) * out);
  layers::linear_forward(batch, in, out, xf.data(), in, wf.data(), in, bf.data(), y.data(), out,
                         scratch);
  EXPECT_LT(relative_error(y, reference::linear(batch, in, out, xd, wd, b)), 1e-6);
  std::vector<float> dw(w.size(), 0.0f), db(out, 0.0f), dx(x.size(), NAN);
  layers::linear_backward(batch, in, out, xf.data(), in, wf.data(), in, rf.data(), out, dw.data(),
                          in, db.data(), dx.data(), in, scratch);
  Vec nx(x.size()), nw(w.size()), nb(out);
  const auto loss_x = [&](const Vec& v) {
    return dot(r, reference::linear(batch, in, out, v, wd, b));
  };
  const auto loss_w = [&](const Vec& v) {
    return dot(r, reference::linear(batch, in, out, xd, v, b));
  };
  const auto loss_b = [&](const Vec& v) {
    return dot(r, reference::linear(batch, in, out, xd, wd, v));
  };
  for (std::size_t i = 0; i < x.size(); ++i) nx[i] = numeric_derivative(loss_x, xd, i, 1e-4);
  for (std::size_t i = 0; i < w.size(); ++i) nw[i] = numeric_derivative(loss_w, wd, i, 1e-4);
  for (int i = 0; i < out; ++i) nb[i] = numeric_derivative(loss_b, b, i, 1e-4);
  EXPECT_LT(relative_error(dx, nx), 1e-5);
  EXPECT_LT(relative_error(dw, nw), 1e-5);
  EXPECT_LT(relative_error(db, nb), 1e-5);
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
