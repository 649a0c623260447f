// The data-parallel seam without MPI: two Trainers in two threads of one process, each a "rank"
// loading its half of every global batch, with a shared-memory stand-in for MPI_Allreduce. The
// result must match the one-rank run up to floating-point summation order.
#include <gtest/gtest.h>

#include <barrier>
#include <cmath>
#include <thread>

#include "seegrasp/nn/model.hpp"
#include "seegrasp/train/trainer.hpp"
#include "train_fixture.hpp"

namespace seegrasp::train {
namespace {

namespace fs = std::filesystem;

// Sums each rank's values in rank order, so every rank gets the same bits (as MPI promises for
// one reduction order).
class FakeAllreduce {
 public:
  explicit FakeAllreduce(int ranks) : barrier_(ranks), inputs_(std::size_t(ranks)) {}

  template <typename T>
  void sum(int rank, std::span<T> values) {
    inputs_[std::size_t(rank)] = {values.data(), values.size() * sizeof(T)};
    barrier_.arrive_and_wait();
    std::vector<T> total(values.size(), T(0));
    for (const auto& [data, bytes] : inputs_) {
      const T* v = static_cast<const T*>(data);
      for (std::size_t i = 0; i < total.size(); ++i) total[i] += v[i];
    }
    barrier_.arrive_and_wait();  // everyone has read every input
    std::copy(total.begin(), total.end(), values.begin());
    barrier_.arrive_and_wait();
  }

 private:
  std::barrier<> barrier_;
  std::vector<std::pair<const void*, std::size_t>> inputs_;
};

std::vector<nn::Tensor> weights_of(const fs::path& path) {
  const nn::Model m = nn::load_model(path);
  return {m.weights.tensors().begin(), m.weights.tensors().end()};
}

TEST(DataParallel, TwoRanksInOneProcessMatchOneRank) {
  testing::TempDir dir("dp");
  testing::write_tiny_dataset(dir / "tiny.h5");
  testing::write_tiny_model(dir / "init.safetensors");
  TrainerConfig c = testing::tiny_config(dir / "tiny.h5", dir / "init.safetensors", dir / "one");
  c.optimizer = OptimizerKind::Sgd;
  c.learning_rate = 0.05;
  c.batch_size = 7;  // odd: the halves differ in size, and the epoch's last batch is short
  TrainerHooks quiet;
  quiet.progress = nullptr;
  quiet.message = [](const std::string&) {};
  std::size_t pairs_one = 0;
  TrainerHooks counting = quiet;
  counting.on_batch = [&](const LoadedBatch& b) { pairs_one += b.size(); };
  const TrainingSummary one = Trainer(c, counting).run();

  c.run_dir = dir / "two";
  FakeAllreduce reduce(2);
  std::vector<std::thread> ranks;
  std::vector<TrainingSummary> summaries(2);
  std::vector<std::size_t> pairs_seen(2, 0);
  // Every rank inspects the run folder before rank 0 starts writing into it (MPI: a barrier).
  std::barrier constructed(2);
  for (int r = 0; r < 2; ++r) {
    ranks.emplace_back([&, r] {
      TrainerHooks h = quiet;
      h.parallel.rank = r;
      h.parallel.ranks = 2;
      h.parallel.sum_gradients = [&, r](nn::Gradients& g) {
        for (auto& t : g.tensors()) reduce.sum<float>(r, t.span());
      };
      h.parallel.sum_values = [&, r](std::span<double> v) { reduce.sum<double>(r, v); };
      h.on_batch = [&, r](const LoadedBatch& b) { pairs_seen[std::size_t(r)] += b.size(); };
      Trainer trainer(c, h);
      constructed.arrive_and_wait();
      summaries[std::size_t(r)] = trainer.run();
    });
  }
  for (auto& t : ranks) t.join();

  // Each rank saw about half of the pairs; together all of them.
  EXPECT_EQ(pairs_seen[0] + pairs_seen[1], pairs_one);
  EXPECT_GT(pairs_seen[0], 0u);
  EXPECT_GT(pairs_seen[1], pairs_seen[0]);  // [n/2, n) is the larger half of an odd batch
  EXPECT_NEAR(summaries[0].best_valid_loss, one.best_valid_loss, 1e-5 * one.best_valid_loss);
  EXPECT_EQ(summaries[0].best_valid_loss, summaries[1].best_valid_loss);  // ranks agree
  // Rank 0 alone wrote the files.
  ASSERT_TRUE(fs::exists(dir / "two/last.safetensors"));

  const auto w0 = weights_of(dir / "init.safetensors");
  const auto a = weights_of(dir / "one/last.safetensors");
  const auto b = weights_of(dir / "two/last.safetensors");
  double worst = 0;
  for (std::size_t t = 0; t < a.size(); ++t) {
    double diff = 0, norm = 0;
    for (std::size_t i = 0; i < a[t].size(); ++i) {
      const double da = double(a[t].values[i]) - w0[t].values[i];
      const double db = double(b[t].values[i]) - w0[t].values[i];
      diff += (da - db) * (da - db);
      norm += da * da;
    }
    const double rel = std::sqrt(diff / std::max(norm, 1e-30));
    EXPECT_LE(rel, 5e-5) << a[t].name;  // measured 7e-6 (SGD, 16 steps); 1 rank vs 2 in float32
    worst = std::max(worst, rel);
  }
  RecordProperty("largest_relative_update_difference", std::to_string(worst));
}

}  // namespace
}  // namespace seegrasp::train
