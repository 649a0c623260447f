// Sharded generation without MPI: three "ranks" in three threads of one process, with a
// shared-memory stand-in for MPI_Allgatherv, make their shards; the merge must be the file that
// generate_dataset writes in one process, byte for byte. (tests/parallel runs the real mpirun.)
#include <gtest/gtest.h>

#include <barrier>
#include <thread>

#include "expert_test_util.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/expert/dataset_generation.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/expert/sharded_generation.hpp"

namespace seegrasp::expert {
namespace {

namespace fs = std::filesystem;

class FakeAllgather {
 public:
  explicit FakeAllgather(int ranks) : barrier_(ranks), slots_(std::size_t(ranks)) {}
  std::vector<std::vector<std::uint64_t>> operator()(int rank,
                                                     const std::vector<std::uint64_t>& mine) {
    slots_[std::size_t(rank)] = mine;
    barrier_.arrive_and_wait();
    auto all = slots_;
    barrier_.arrive_and_wait();  // everyone has copied before the next meeting overwrites
    return all;
  }

 private:
  std::barrier<> barrier_;
  std::vector<std::vector<std::uint64_t>> slots_;
};

TEST(ShardedGeneration, ThreeShardsMergeIntoTheOneProcessFile) {
  GeneratorConfig config = test::small_config();
  config.image.size = 32;
  config.world.camera.resolution = 32;
  GenerationOptions options;
  options.pairs = 120;
  options.seed = 9;
  options.threads = 1;
  options.robot = &test::panda();
  options.progress_interval_s = 0.02;
  const fs::path one = test::scratch_path("one.h5"), out = test::scratch_path("sharded.h5");
  const GenerationStats reference = generate_dataset(one, config, options);

  constexpr int kRanks = 3;
  FakeAllgather gather(kRanks);
  std::vector<ShardResult> results(kRanks);
  std::vector<std::thread> ranks;
  for (int r = 0; r < kRanks; ++r) {
    ranks.emplace_back([&, r] {
      ShardExchange exchange{.rank = r, .ranks = kRanks,
                             .allgather = [&, r](const std::vector<std::uint64_t>& mine) {
                               return gather(r, mine);
                             }};
      results[std::size_t(r)] = generate_shard(out, config, options, exchange);
    });
  }
  for (auto& t : ranks) t.join();

  std::uint64_t pairs = 0, demos = 0;
  for (const ShardResult& s : results) {
    EXPECT_EQ(s.demos_needed, reference.demos);  // every rank agrees on K
    pairs += s.stats.pairs;
    demos += s.stats.demos;
  }
  EXPECT_EQ(pairs, reference.pairs);
  EXPECT_EQ(demos, reference.demos);

  std::vector<fs::path> shards;
  for (int r = 0; r < kRanks; ++r) shards.push_back(shard_path(out, r, kRanks));
  const GenerationStats merged = merge_shards(out, config, options, shards, reference.demos);
  EXPECT_EQ(merged.pairs, reference.pairs);
  remove_shards(out, kRanks);
  for (const auto& s : shards) EXPECT_FALSE(fs::exists(s)) << s;
  EXPECT_TRUE(read_file(one, 1 << 28) == read_file(out, 1 << 28))
      << "the merged file differs from the one-process file";
  test::remove_scratch();
}

TEST(ShardedGeneration, RefusesAnExchangeWithoutCollective) {
  GenerationOptions options;
  options.robot = &test::panda();
  EXPECT_THROW(generate_shard(test::scratch_path("x.h5"), test::small_config(), options,
                              ShardExchange{.rank = 0, .ranks = 2, .allgather = {}}),
               ConfigError);
  EXPECT_THROW(generate_shard(test::scratch_path("x.h5"), test::small_config(), options,
                              ShardExchange{.rank = 2, .ranks = 2, .allgather = [](const auto& m) {
                                              return std::vector<std::vector<std::uint64_t>>{m};
                                            }}),
               ConfigError);
}

}  // namespace
}  // namespace seegrasp::expert
