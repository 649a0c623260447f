// The bfloat16 products (AVX-512 BF16) against the naive double reference. Tolerances come from
// the formats, not from what the kernel happened to give: bf16 keeps 8 significant bits
// (unit roundoff u_b = 2^-8), float32 24 (u = 2^-24). A product of two rounded operands is
// within (2 u_b + u_b^2) |a b| of the exact one; a float32 sum of k terms (plus C's start value)
// is within (k + 1) u of its exact value, relative to the sum of the terms' magnitudes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "kernel_table.hpp"
#include "layers.hpp"
#include "reference.hpp"
#include "seegrasp/nn/half.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/kernels.hpp"

namespace seegrasp::nn {
namespace {

constexpr double kUnitBf16 = 0x1p-8, kUnitF32 = 0x1p-24;

// What the kernels' conversion instruction (vcvtne2ps2bf16) gives: nearest even, NaN kept,
// float32 subnormals flushed to (signed) zero. half.hpp's f32_to_bf16 keeps subnormals.
float round_like_hardware(float x) {
  if (std::fpclassify(x) == FP_SUBNORMAL) return std::signbit(x) ? -0.0f : 0.0f;
  return bf16_to_f32(f32_to_bf16(x));
}

class Bf16Products : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!bf16_products_available()) GTEST_SKIP() << "no AVX-512 BF16 on this CPU";
  }
  const detail::KernelTable& k() const { return detail::active_kernels(); }
};

struct Shape {
  int m, n, k;
};

// C = beta C0 + alpha op(A) op(B) by the kernel, checked element by element against (1) the
// double product of the operands rounded as the kernel rounds them (only float32 summation may
// differ) and (2) the double product of the float32 operands (bf16's precision on top).
void check_gemm(const detail::KernelTable& k, Shape s, bool ta, bool tb, float alpha, float beta) {
  const int lda = (ta ? s.m : s.k) + 3, ldb = (tb ? s.k : s.n) + 1, ldc = s.n + 5;
  const auto a =
      reference::to_float(reference::random_vector(std::size_t(lda) * (ta ? s.k : s.m), 11));
  const auto b =
      reference::to_float(reference::random_vector(std::size_t(ldb) * (tb ? s.n : s.k), 12));
  const auto c0 = reference::to_float(reference::random_vector(std::size_t(ldc) * s.m, 13));
  auto c = c0;
  std::vector<float> workspace(k.gemm_bf16_workspace(s.m, s.n, s.k));
  k.gemm_bf16(ta, tb, s.m, s.n, s.k, alpha, a.data(), lda, b.data(), ldb, beta, c.data(), ldc,
              workspace.data());
  // op(A) and op(B) as [i][p] and [j][p], exact and rounded as the kernel rounds them.
  reference::Vec ae(std::size_t(s.m) * s.k), ar(ae.size()), be(std::size_t(s.n) * s.k),
      br(be.size());
  for (int p = 0; p < s.k; ++p) {
    for (int i = 0; i < s.m; ++i) {
      const float v = a[ta ? p * lda + i : i * lda + p];
      ae[std::size_t(i) * s.k + p] = double(alpha) * v;
      ar[std::size_t(i) * s.k + p] = round_like_hardware(alpha * v);
    }
    for (int j = 0; j < s.n; ++j) {
      const float v = b[tb ? j * ldb + p : p * ldb + j];
      be[std::size_t(j) * s.k + p] = v;
      br[std::size_t(j) * s.k + p] = round_like_hardware(v);
    }
  }
  double worst_rounded = 0, worst_exact = 0;  // error / its bound, worst element
  for (int i = 0; i < s.m; ++i) {
    for (int j = 0; j < s.n; ++j) {
      double rounded = 0, exact = 0, magnitude = 0;
      for (int p = 0; p < s.k; ++p) {
        const double t = ar[std::size_t(i) * s.k + p] * br[std::size_t(j) * s.k + p];
        rounded += t;
        magnitude += std::abs(t);
        exact += ae[std::size_t(i) * s.k + p] * be[std::size_t(j) * s.k + p];
      }
      const double start = double(static_cast<float>(beta * c0[i * ldc + j]));
      const double scale = magnitude + std::abs(start) + 1e-30;
      const double got = c[i * ldc + j];
      worst_rounded = std::max(
          worst_rounded, std::abs(got - (start + rounded)) / ((s.k + 1) * kUnitF32 * scale));
      worst_exact = std::max(worst_exact, std::abs(got - (start + exact)) /
                                              ((2 * kUnitBf16 + kUnitBf16 * kUnitBf16 +
                                                (s.k + 1) * kUnitF32) * scale));
    }
  }
  EXPECT_LE(worst_rounded, 1.0) << s.m << "x" << s.n << "x" << s.k << " trans " << ta << tb;
  EXPECT_LE(worst_exact, 1.0) << s.m << "x" << s.n << "x" << s.k << " trans " << ta << tb;
  EXPECT_EQ(c[s.n], c0[s.n]);  // padding columns of C stay untouched
}

TEST_F(Bf16Products, GemmMatchesTheDoubleReferenceInEveryTransposition) {
  // Odd depths (a last pair with one value), shapes past every block (k 256, rows 128,
  // columns 2016) and narrow edges (n < one vector).
  for (const Shape s : {Shape{37, 53, 71}, Shape{9, 5, 1}, Shape{17, 13, 2}}) {
    for (const bool ta : {false, true}) {
      for (const bool tb : {false, true}) {
        for (const float beta : {0.0f, 1.0f, 0.5f}) check_gemm(k(), s, ta, tb, 0.75f, beta);
      }
    }
  }
  for (const bool ta : {false, true}) check_gemm(k(), Shape{133, 2050, 301}, ta, !ta, 1.0f, 1.0f);
}

TEST_F(Bf16Products, ResultsDoNotDependOnHowCallersSplitTheMatrix) {
  // The training session cuts the head's GEMMs into column blocks whose width follows the
  // thread count: the same element must come out bit-identical whichever block computes it.
  const int m = 40, n = 150, kk = 333;
  const auto a = reference::to_float(reference::random_vector(std::size_t(m) * kk, 21));
  const auto b = reference::to_float(reference::random_vector(std::size_t(n) * kk, 22));
  std::vector<float> whole(std::size_t(m) * n), parts(std::size_t(m) * n);
  std::vector<float> workspace(k().gemm_bf16_workspace(m, n, kk));
  k().gemm_bf16(false, true, m, n, kk, 1.0f, a.data(), kk, b.data(), kk, 0.0f, whole.data(), n,
                workspace.data());
  for (const int cut : {1, 7, 64, 97}) {
    for (const auto& [j0, j1] : {std::pair{0, cut}, std::pair{cut, n}}) {
      for (const auto& [i0, i1] : {std::pair{0, 3}, std::pair{3, m}}) {
        k().gemm_bf16(false, true, i1 - i0, j1 - j0, kk, 1.0f, a.data() + i0 * kk, kk,
                      b.data() + j0 * kk, kk, 0.0f, parts.data() + i0 * n + j0, n,
                      workspace.data());
      }
    }
    EXPECT_EQ(parts, whole) << "cut at column " << cut;
  }
}

TEST_F(Bf16Products, NanPropagatesAndSubnormalsFlushLikeTheConversion) {
  const int m = 3, n = 20, kk = 5;
  std::vector<float> a(m * kk, 1.0f), b(kk * n, 1.0f), c(m * n, 0.0f);
  a[1 * kk + 2] = std::numeric_limits<float>::quiet_NaN();  // row 1
  b[0 * n + 4] = 1e-39f;  // a float32 subnormal: zero after rounding, so column 4 sums 4
  std::vector<float> workspace(k().gemm_bf16_workspace(m, n, kk));
  k().gemm_bf16(false, false, m, n, kk, 1.0f, a.data(), kk, b.data(), n, 0.0f, c.data(), n,
                workspace.data());
  for (int j = 0; j < n; ++j) EXPECT_TRUE(std::isnan(c[n + j])) << j;
  EXPECT_EQ(c[4], 4.0f);
  EXPECT_EQ(c[5], 5.0f);
}

TEST_F(Bf16Products, LayersGemmRoutesBf16ProductsToTheBf16Kernel) {
  const int m = 8, n = 16, kk = 4;
  // 1 + 2^-10 is not a bf16 value: the bf16 product sees 1, the float32 one 1 + 2^-10.
  std::vector<float> a(m * kk, 1.0f + 0x1p-10f), b(kk * n, 1.0f), c(m * n), d(m * n);
  layers::Scratch scratch;
  layers::gemm(false, false, m, n, kk, 1.0f, a.data(), kk, b.data(), n, 0.0f, c.data(), n, scratch,
               layers::Products::F32);
  layers::gemm(false, false, m, n, kk, 1.0f, a.data(), kk, b.data(), n, 0.0f, d.data(), n, scratch,
               layers::Products::Bf16);
  EXPECT_EQ(c[0], 4.0f * (1.0f + 0x1p-10f));
  EXPECT_EQ(d[0], 4.0f);
}

// Convolution shapes at tile edges: odd (kx, c) rows (a last pair with the next pixel's value,
// weighted 0), channels below, at and past one vector, stride 4, kernels past a small map.
const layers::ConvShape kConvShapes[] = {
    {3, 27, 27, 19, 11, 4, 2}, {1, 23, 23, 16, 11, 4, 2}, {5, 11, 11, 37, 5, 1, 2},
    {7, 6, 6, 70, 3, 1, 1},    {16, 5, 5, 48, 3, 1, 1},   {1, 4, 4, 2, 5, 1, 2},
};

std::vector<double> rounded(const reference::Vec& v) {
  std::vector<double> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = round_like_hardware(float(v[i]));
  return out;
}

TEST_F(Bf16Products, DirectConvolutionMatchesTheDoubleReferenceOnRoundedOperands) {
  for (const auto& s : kConvShapes) {
    const auto x = reference::random_vector(s.input_size(), 81);
    const auto w = reference::random_vector(s.weight_size(), 82);
    const auto b = reference::random_vector(s.out_channels, 83);
    const int rows = s.in_height + 2 * s.padding, cols = s.in_width + 2 * s.padding;
    const int row = cols * s.in_channels, cout = s.out_channels, kk = s.kernel;
    auto padded = reference::to_padded_hwc(x, s.in_channels, s.in_height, s.in_width, s.padding,
                                           rows, cols);
    padded.resize(padded.size() + 1, 0.0f);  // a last pair may read one element past the map
    std::vector<std::uint16_t> xb(padded.size());
    k().to_bf16(padded.data(), xb.data(), padded.size());
    const auto wf = reference::to_float(w), bf = reference::to_float(b);
    std::vector<std::uint32_t> packed(k().conv_bf16_weights_words(cout, s.in_channels, kk));
    k().conv_pack_weights_bf16(cout, s.in_channels, kk, wf.data(), packed.data());
    std::vector<std::int32_t> pair_offset, p_in(s.positions()), p_out(s.positions());
    const int row_pairs = (kk * s.in_channels + 1) / 2;
    for (int ky = 0; ky < kk; ++ky)
      for (int t = 0; t < row_pairs; ++t) pair_offset.push_back(ky * row + 2 * t);
    ASSERT_EQ(int(pair_offset.size()), k().conv_bf16_pairs(s.in_channels, kk));
    for (int p = 0; p < s.positions(); ++p) {
      p_in[p] = (p / s.out_width()) * s.stride * row + (p % s.out_width()) * s.stride * s.in_channels;
      p_out[p] = p * cout;
    }
    const detail::DirectConvBf16 d{int(pair_offset.size()), s.positions(), cout,
                                   pair_offset.data(), p_in.data(), p_out.data()};
    std::vector<float> y(s.output_size(), NAN);
    const int cut = s.positions() / 3 + 1;  // split by positions, as threads may
    k().conv_direct_bf16(d, packed.data(), bf.data(), xb.data(), y.data(), 0, cut, 0, cout, true);
    k().conv_direct_bf16(d, packed.data(), bf.data(), xb.data(), y.data(), cut, s.positions(), 0,
                         cout, true);
    // relu(b + sum of rounded x times rounded w), and its terms' magnitude for the bound.
    const auto xr = rounded(x), wr = rounded(w);
    double worst = 0;
    for (int co = 0; co < cout; ++co)
      for (int p = 0; p < s.positions(); ++p) {
        const int oy = p / s.out_width(), ox = p % s.out_width();
        double sum = bf[co], magnitude = std::abs(bf[co]);
        for (int ci = 0; ci < s.in_channels; ++ci)
          for (int ky = 0; ky < kk; ++ky)
            for (int kx = 0; kx < kk; ++kx) {
              const int iy = oy * s.stride - s.padding + ky, ix = ox * s.stride - s.padding + kx;
              if (iy < 0 || iy >= s.in_height || ix < 0 || ix >= s.in_width) continue;
              const double t = xr[(ci * s.in_height + iy) * s.in_width + ix] *
                               wr[((co * s.in_channels + ci) * kk + ky) * kk + kx];
              sum += t;
              magnitude += std::abs(t);
            }
        const double bound = (s.patch_size() + 2) * kUnitF32 * magnitude + 1e-30;
        worst = std::max(worst, std::abs(double(y[p * cout + co]) - std::max(sum, 0.0)) / bound);
      }
    EXPECT_LE(worst, 1.0) << "in " << s.in_channels << "x" << s.in_height << " kernel " << kk;
  }
}

// dW[k][co] - 0.5 (the start value) against central differences of the float32-operand loss
// sum(dy * conv(x, W)) in double, on sampled coordinates, within bf16's bound:
// (2 u_b + u_b^2 + (n + 2) u) times the terms' magnitude.
void expect_central_differences(const layers::ConvShape& s, const std::vector<reference::Vec>& x,
                                const std::vector<reference::Vec>& dy,
                                const std::vector<float>& dw, int ld) {
  const int images = static_cast<int>(x.size()), ow = s.out_width(), depth = s.patch_size();
  const int cout = s.out_channels;
  const auto loss = [&](int k, int co, double delta) {
    const int ky = k / (s.kernel * s.in_channels), kx = (k / s.in_channels) % s.kernel;
    const int ci = k % s.in_channels;
    double sum = 0, magnitude = 0;
    for (int g = 0; g < images; ++g)
      for (int p = 0; p < s.positions(); ++p) {
        const int iy = (p / ow) * s.stride - s.padding + ky, ix = (p % ow) * s.stride - s.padding + kx;
        if (iy < 0 || iy >= s.in_height || ix < 0 || ix >= s.in_width) continue;
        const double t = double(float(x[g][(ci * s.in_height + iy) * s.in_width + ix])) *
                         double(float(dy[g][co * s.positions() + p]));
        sum += t * delta;  // the one weight's share of the loss, moved by delta
        magnitude += std::abs(t);
      }
    return std::pair{sum, magnitude};
  };
  Rng pick(99);
  for (int sample = 0; sample < 12; ++sample) {
    const int k = int(pick.below(depth)), co = int(pick.below(cout));
    const double h = 1e-3;
    const double numeric = (loss(k, co, h).first - loss(k, co, -h).first) / (2 * h);
    const double magnitude = loss(k, co, 1).second;
    const double got = dw[std::size_t(k) * ld + co] - 0.5;
    // (+ the float32 rounding of the stored start value 0.5 plus the sum)
    const double bound = (2 * kUnitBf16 + kUnitBf16 * kUnitBf16 +
                          (images * s.positions() + 2) * kUnitF32) * magnitude +
                         2 * kUnitF32 * (0.5 + std::abs(got));
    EXPECT_LE(std::abs(got - numeric), bound) << "k " << k << " co " << co;
  }
}

TEST_F(Bf16Products, WeightGradientPairsNeighbouringPositionsOfEveryImage) {
  for (const auto& s : kConvShapes) {
    const int images = 2, cout = s.out_channels, depth = s.patch_size(), ow = s.out_width();
    const int rows = s.in_height + 2 * s.padding, cols = s.in_width + 2 * s.padding;
    const int row = cols * s.in_channels, half = (ow + 1) / 2;
    const std::size_t map = std::size_t(rows) * row + 3, grads = std::size_t(s.positions()) * cout;
    std::vector<reference::Vec> x(images), dy(images);
    std::vector<float> xs(images * map), dys(images * grads);
    std::vector<std::uint32_t> xp(xs.size()), dyp(std::size_t(images) * s.out_height() * half * cout);
    std::vector<std::int32_t> pair_in, pair_dy;
    for (int g = 0; g < images; ++g) {
      x[g] = reference::random_vector(s.input_size(), 90 + g);
      dy[g] = reference::random_vector(s.output_size(), 95 + g);  // CHW
      const auto padded = reference::to_padded_hwc(x[g], s.in_channels, s.in_height, s.in_width,
                                                   s.padding, rows, cols);
      std::copy(padded.begin(), padded.end(), xs.begin() + g * map);
      k().pair_bf16(xs.data() + g * map, map, s.stride * s.in_channels, xp.data() + g * map);
      for (int q = 0; q < s.positions(); ++q)
        for (int co = 0; co < cout; ++co) dys[g * grads + q * cout + co] = float(dy[g][co * s.positions() + q]);
      for (int oy = 0; oy < s.out_height(); ++oy)
        for (int j = 0; j < half; ++j) {
          const int q = oy * ow + 2 * j;
          pair_in.push_back(int(g * map) + oy * s.stride * row + 2 * j * s.stride * s.in_channels);
          pair_dy.push_back(int(pair_dy.size()) * cout);
          const float* second = 2 * j + 1 < ow ? dys.data() + g * grads + (q + 1) * cout : nullptr;
          k().interleave_bf16(dys.data() + g * grads + q * cout, second, cout, dyp.data() + pair_dy.back());
        }
    }
    std::vector<std::int32_t> k_offset;
    for (int ky = 0; ky < s.kernel; ++ky)
      for (int kx = 0; kx < s.kernel; ++kx)
        for (int c = 0; c < s.in_channels; ++c) k_offset.push_back(ky * row + kx * s.in_channels + c);
    const detail::WeightGradientBf16 d{depth, int(pair_in.size()), cout, k_offset.data(),
                                       pair_in.data(), pair_dy.data()};
    const int ld = cout + 1;
    std::vector<float> dw(std::size_t(depth) * ld, 0.5f);
    k().conv_weight_gradient_bf16(d, xp.data(), dyp.data(), dw.data(), ld, 0, depth);
    double worst = 0;
    for (int ky = 0; ky < s.kernel; ++ky)
      for (int kx = 0; kx < s.kernel; ++kx)
        for (int ci = 0; ci < s.in_channels; ++ci)
          for (int co = 0; co < cout; ++co) {
            double sum = 0.5, magnitude = 0.5;
            for (int g = 0; g < images; ++g)
              for (int p = 0; p < s.positions(); ++p) {
                const int iy = (p / ow) * s.stride - s.padding + ky, ix = (p % ow) * s.stride - s.padding + kx;
                if (iy < 0 || iy >= s.in_height || ix < 0 || ix >= s.in_width) continue;
                const double t = round_like_hardware(float(x[g][(ci * s.in_height + iy) * s.in_width + ix])) *
                                 round_like_hardware(float(dy[g][co * s.positions() + p]));
                sum += t;
                magnitude += std::abs(t);
              }
            const double got = dw[std::size_t((ky * s.kernel + kx) * s.in_channels + ci) * ld + co];
            worst = std::max(worst, std::abs(got - sum) /
                                        ((images * s.positions() + 2) * kUnitF32 * magnitude));
          }
    EXPECT_LE(worst, 1.0) << "in " << s.in_channels << "x" << s.in_height << " kernel " << s.kernel;
    expect_central_differences(s, x, dy, dw, ld);
  }
}

TEST(PeakFlops, MeasuresTheMultiplyAddLoopOnEveryThread) {
  const PeakFlops p = measure_peak_flops(2, 0.02);
  EXPECT_EQ(p.threads, 2);
  EXPECT_GT(p.fp32_gflops, 0.1);
  EXPECT_GT(p.fp32_wall_gflops, 0.0);
  EXPECT_EQ(p.bf16_gflops > 0, bf16_products_available());
}

}  // namespace
}  // namespace seegrasp::nn
