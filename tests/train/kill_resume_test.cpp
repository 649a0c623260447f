// `seegrasp train` killed with SIGKILL at random moments, then resumed: the final files equal an
// uninterrupted run's byte for byte, and nothing half-written ever sits under a final name.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/safetensors.hpp"
#include "train_fixture.hpp"

extern char** environ;

namespace seegrasp::train {
namespace {

namespace fs = std::filesystem;
using testing::bytes_of;

pid_t start(const std::vector<std::string>& args) {
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  EXPECT_EQ(rc, 0) << "cannot start " << argv[0];
  return pid;
}

int wait_for(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

std::vector<std::string> train_args(const fs::path& dataset, const fs::path& init,
                                    const fs::path& run, bool resume) {
  std::vector<std::string> a = {SEEGRASP_CLI, "train", "--dataset", dataset.string(),
                                "--out", run.string(), "--init", init.string(),
                                "--steps", "40", "--batch", "4", "--lr", "0.001",
                                "--lr-step", "1", "--dropout", "0.2", "--seed", "3",
                                "--checkpoint-every", "4", "--log-every", "1",
                                "--threads", "1"};
  if (resume) a.push_back("--resume");
  return a;
}

// Every file under a final name is complete: safetensors parse, models load.
void expect_complete_files(const fs::path& run) {
  for (const char* name : {"checkpoint.safetensors", "model.safetensors", "last.safetensors"}) {
    const fs::path p = run / name;
    if (!fs::exists(p)) continue;
    EXPECT_NO_THROW(nn::safetensors::Reader::open(p)) << p;
    if (std::string(name) != "checkpoint.safetensors") {
      EXPECT_NO_THROW(nn::load_model(p)) << p;
    }
  }
}

TEST(KillAndResume, SigkillAtRandomMomentsThenResumeEndsBitIdentical) {
  testing::TempDir dir("kill");
  testing::write_tiny_dataset(dir / "tiny.h5");
  testing::write_tiny_model(dir / "init.safetensors");
  const fs::path dataset = dir / "tiny.h5", init = dir / "init.safetensors";

  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(wait_for(start(train_args(dataset, init, dir / "straight", false))), 0);
  const double straight_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string last = bytes_of(dir / "straight/last.safetensors");
  const std::string best = bytes_of(dir / "straight/model.safetensors");

  Rng rng(2024);
  int killed_mid_run = 0;
  for (int trial = 0; trial < 3; ++trial) {
    const fs::path run = dir / ("killed" + std::to_string(trial));
    const pid_t pid = start(train_args(dataset, init, run, false));
    // Somewhere in the run: start-up, a step, a checkpoint or a model being written.
    const double at = rng.uniform(0.05, 0.9) * straight_s;
    std::this_thread::sleep_for(std::chrono::duration<double>(at));
    const bool was_running = kill(pid, SIGKILL) == 0;
    const int status = wait_for(pid);
    if (was_running && WIFSIGNALED(status)) ++killed_mid_run;
    expect_complete_files(run);
    // Resume until done (a run killed before writing config.json starts afresh).
    const bool started = fs::exists(run / "config.json");
    ASSERT_EQ(wait_for(start(train_args(dataset, init, run, started))), 0) << "trial " << trial;
    EXPECT_TRUE(bytes_of(run / "last.safetensors") == last) << "trial " << trial;
    EXPECT_TRUE(bytes_of(run / "model.safetensors") == best) << "trial " << trial;
  }
  // The timing is random; the test means something only if most kills hit a running trainer.
  EXPECT_GE(killed_mid_run, 2);
  RecordProperty("killed_mid_run", killed_mid_run);
}

}  // namespace
}  // namespace seegrasp::train
