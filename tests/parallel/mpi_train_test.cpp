// `mpirun -np 2 seegrasp train` against one process: the same global batches, rate and
// order, so the final weights agree up to float32 summation order; and a 2-rank run killed with
// SIGKILL resumes on 1 rank and finishes.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "mpi_run.hpp"
#include "seegrasp/nn/model.hpp"
#include "train_fixture.hpp"

namespace seegrasp::parallel {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::vector<std::string> train_args(const train::testing::TempDir& dir, const std::string& run,
                                    const std::string& steps, bool resume = false) {
  std::vector<std::string> a = {"train", "--dataset", (dir / "tiny.h5").string(), "--out",
                                (dir / run).string(), "--init",
                                (dir / "init.safetensors").string(), "--steps", steps,
                                "--batch", "7", "--lr", "0.002", "--lr-step", "2", "--seed", "3",
                                "--checkpoint-every", "4", "--log-every", "2", "--threads", "1",
                                // float32 products: the ranks' sums are compared with one
                                // process's at float32 rounding
                                "--precision", "fp32",
                                // 40 kB buckets: the head's weight is reduced in pieces and the
                                // convolutions packed together, both paths of the reducer.
                                "--bucket-mb", "0.04"};
  if (resume) a.push_back("--resume");
  return a;
}

struct Difference {
  double weights = 0;  // max over tensors of |a - b| / |a| (L2)
  double updates = 0;  // the same for the change from the initial weights
};

Difference compare(const fs::path& a_path, const fs::path& b_path, const fs::path& init_path) {
  const nn::Model a = nn::load_model(a_path), b = nn::load_model(b_path),
                  w0 = nn::load_model(init_path);
  Difference d;
  const auto ta = a.weights.tensors(), tb = b.weights.tensors(), t0 = w0.weights.tensors();
  EXPECT_EQ(ta.size(), tb.size());
  for (std::size_t t = 0; t < ta.size() && t < tb.size(); ++t) {
    double diff = 0, norm = 0, unorm = 0;
    for (std::size_t i = 0; i < ta[t].size(); ++i) {
      const double x = ta[t].values[i], y = tb[t].values[i], x0 = t0[t].values[i];
      diff += (x - y) * (x - y);
      norm += x * x;
      unorm += (x - x0) * (x - x0);
    }
    d.weights = std::max(d.weights, std::sqrt(diff / std::max(norm, 1e-30)));
    d.updates = std::max(d.updates, std::sqrt(diff / std::max(unorm, 1e-30)));
  }
  return d;
}

class MpiTrain : public ::testing::Test {
 protected:
  void SetUp() override {
    train::testing::write_tiny_dataset(dir_ / "tiny.h5");
    train::testing::write_tiny_model(dir_ / "init.safetensors");
  }
  train::testing::TempDir dir_{"mpi"};
};

TEST_F(MpiTrain, TwoRanksMatchOneRankWithin1e5) {
  const auto one = testing::run(testing::cli({}, train_args(dir_, "one", "24")), dir_ / "one.log");
  ASSERT_TRUE(one.ok()) << one.output;
  const auto two = testing::run(testing::cli(testing::mpirun(2), train_args(dir_, "two", "24")),
                                dir_ / "two.log");
  ASSERT_TRUE(two.ok()) << two.output;
  EXPECT_NE(two.output.find("2 ranks"), std::string::npos) << two.output;
  EXPECT_NE(two.output.find("allreduce"), std::string::npos) << two.output;

  const Difference d = compare(dir_ / "one/last.safetensors", dir_ / "two/last.safetensors",
                               dir_ / "init.safetensors");
  EXPECT_LE(d.weights, 1e-5);
  EXPECT_LE(d.updates, 1e-3);  // the stricter measure: the difference against what was learnt
  RecordProperty("max_relative_weight_difference", std::to_string(d.weights));
  RecordProperty("max_relative_update_difference", std::to_string(d.updates));
  std::printf("2 ranks vs 1: max relative weight difference %.3g, update difference %.3g\n",
              d.weights, d.updates);
  // Rank 0 alone wrote the run folder: one log, whose rows are the steps 2, 4, ...
  const std::string log_two = testing::read_text(dir_ / "two/log.csv");
  const std::string log_one = testing::read_text(dir_ / "one/log.csv");
  EXPECT_EQ(std::count(log_two.begin(), log_two.end(), '\n'),
            std::count(log_one.begin(), log_one.end(), '\n'));
}

TEST_F(MpiTrain, KilledTwoRankRunResumesOnOneRank) {
  const std::string steps = "160";
  const auto one = testing::run(testing::cli({}, train_args(dir_, "one", steps)), dir_ / "one.log");
  ASSERT_TRUE(one.ok()) << one.output;

  // Killed (mpirun and both ranks, SIGKILL) soon after its first checkpoint.
  const pid_t job = testing::start(testing::cli(testing::mpirun(2), train_args(dir_, "two", steps)),
                                   dir_ / "two.log");
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (!fs::exists(dir_ / "two/checkpoint.safetensors") &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(50ms);
  ::kill(-job, SIGKILL);
  testing::wait_for(job);
  std::this_thread::sleep_for(200ms);  // the ranks are in the same group: gone with it
  ASSERT_TRUE(fs::exists(dir_ / "two/checkpoint.safetensors"))
      << testing::read_text(dir_ / "two.log");
  if (fs::exists(dir_ / "two/last.safetensors")) {
    GTEST_SKIP() << "the 2-rank run finished before the kill: nothing to resume";
  }

  const auto resumed = testing::run(testing::cli({}, train_args(dir_, "two", steps, true)),
                                    dir_ / "resume.log");
  ASSERT_TRUE(resumed.ok()) << resumed.output;
  EXPECT_NE(resumed.output.find("resuming"), std::string::npos) << resumed.output;
  const Difference d = compare(dir_ / "one/last.safetensors", dir_ / "two/last.safetensors",
                               dir_ / "init.safetensors");
  EXPECT_LE(d.weights, 1e-5);
  RecordProperty("max_relative_weight_difference", std::to_string(d.weights));
}

}  // namespace
}  // namespace seegrasp::parallel
