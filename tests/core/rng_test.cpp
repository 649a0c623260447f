#include "seegrasp/core/rng.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace seegrasp {

TEST(Rng, SameSeedGivesSameStream) {
  Rng a(42), b(42);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.next_u64(), b.next_u64());
}

TEST(Rng, DifferentSeedsDiffer) {
  Rng a(1), b(2);
  int same = 0;
  for (int i = 0; i < 100; ++i) same += a.next_u64() == b.next_u64();
  EXPECT_EQ(same, 0);
}

TEST(Rng, ItemStreamsDependOnSeedAndIndexOnly) {
  Rng a = Rng::for_item(7, 123);
  Rng b = Rng::for_item(7, 123);
  Rng c = Rng::for_item(7, 124);
  const auto x = a.next_u64();
  EXPECT_EQ(x, b.next_u64());
  EXPECT_NE(x, c.next_u64());
}

TEST(Rng, UniformStaysInRangeWithTheRightMean) {
  Rng rng(3);
  double sum = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform(-2.0, 4.0);
    ASSERT_GE(u, -2.0);
    ASSERT_LT(u, 4.0);
    sum += u;
  }
  EXPECT_NEAR(sum / n, 1.0, 0.03);
}

TEST(Rng, NormalHasUnitVariance) {
  Rng rng(5);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    ASSERT_TRUE(std::isfinite(x));
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.02);
}

TEST(Rng, BelowCoversEveryValue) {
  Rng rng(9);
  int counts[7] = {};
  for (int i = 0; i < 70000; ++i) ++counts[rng.below(7)];
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

TEST(Rng, StateRoundTrips) {
  Rng a(11);
  a.next_u64();
  const auto saved = a.state();
  const auto x = a.next_u64();
  Rng b;
  b.set_state(saved);
  EXPECT_EQ(b.next_u64(), x);
}

}  // namespace seegrasp
