#include "seegrasp/train/sample_order.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "seegrasp/core/error.hpp"

namespace seegrasp::train {
namespace {

TEST(SampleOrder, CutsEpochsIntoFullBatchesAndARemainder) {
  const SampleOrder order(10, 4, false, 0);
  EXPECT_EQ(order.steps_per_epoch(), 3u);
  EXPECT_EQ(order.batch_size_at(0), 4);
  EXPECT_EQ(order.batch_size_at(1), 4);
  EXPECT_EQ(order.batch_size_at(2), 2);
  EXPECT_EQ(order.batch_size_at(3), 4);
  EXPECT_EQ(order.pairs_before(3), 10u);
  EXPECT_EQ(order.pairs_before(5), 18u);
  EXPECT_EQ(order.epoch_of(5), 1u);
}

TEST(SampleOrder, WithoutShufflingEveryEpochIsFileOrder) {
  SampleOrder order(10, 4, false, 123);
  std::vector<std::uint64_t> got, all;
  for (std::uint64_t step = 3; step < 6; ++step) {
    order.batch_positions(step, 0, std::uint64_t(order.batch_size_at(step)), got);
    all.insert(all.end(), got.begin(), got.end());
  }
  std::vector<std::uint64_t> expected(10);
  std::iota(expected.begin(), expected.end(), 0u);
  EXPECT_EQ(all, expected);
}

TEST(SampleOrder, ShuffledEpochsArePermutationsThatDependOnSeedAndEpochOnly) {
  const SampleOrder a(1000, 32, true, 7), b(1000, 64, true, 7), c(1000, 32, true, 8);
  const auto p0 = a.epoch_permutation(0), p1 = a.epoch_permutation(1);
  std::vector<std::uint64_t> sorted = p0;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::uint64_t> identity(1000);
  std::iota(identity.begin(), identity.end(), 0u);
  EXPECT_EQ(sorted, identity);
  EXPECT_NE(p0, identity);
  EXPECT_NE(p0, p1);
  EXPECT_EQ(p0, b.epoch_permutation(0));  // the batch size does not change the order
  EXPECT_NE(p0, c.epoch_permutation(0));
}

TEST(SampleOrder, SlicesOfABatchConcatenateToTheBatch) {
  // What ranks of a data-parallel run ask for: the global batch does not depend on the split.
  SampleOrder whole(103, 16, true, 1), parts(103, 16, true, 1);
  for (std::uint64_t step : {0u, 5u, 6u, 7u, 13u}) {
    std::vector<std::uint64_t> all, a, b;
    const auto n = std::uint64_t(whole.batch_size_at(step));
    whole.batch_positions(step, 0, n, all);
    parts.batch_positions(step, 0, n / 3, a);
    parts.batch_positions(step, n / 3, n - n / 3, b);
    a.insert(a.end(), b.begin(), b.end());
    EXPECT_EQ(a, all) << "step " << step;
  }
  std::vector<std::uint64_t> out;
  EXPECT_THROW(whole.batch_positions(6, 0, 17, out), ConfigError);
  EXPECT_THROW(SampleOrder(0, 4, true, 0), ConfigError);
}

}  // namespace
}  // namespace seegrasp::train
