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

TEST(PeakFlops, MeasuresTheMultiplyAddLoopOnEveryThread) {
  const PeakFlops p = measure_peak_flops(2, 0.02);
  EXPECT_EQ(p.threads, 2);
  EXPECT_GT(p.fp32_gflops, 0.1);
  EXPECT_GT(p.fp32_wall_gflops, 0.0);
  EXPECT_EQ(p.bf16_gflops > 0, bf16_products_available());
}

}  // namespace
}  // namespace seegrasp::nn
