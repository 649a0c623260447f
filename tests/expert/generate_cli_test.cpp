// `seegrasp generate` as a user runs it: exit codes and messages for bad options, the JSON
// report, and what Ctrl-C and kill -9 leave behind. Runs the CLI built beside the tests.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "expert_test_util.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/dataset/reader.hpp"

namespace {

namespace fs = std::filesystem;
using seegrasp::expert::test::scratch_path;

const fs::path kCli = fs::path(SEEGRASP_BINARY_DIR) / "seegrasp";

struct CliRun {
  int status = 0;  // waitpid status
  std::string output;  // stdout and stderr together
  int exit_code() const { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }
};

pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    std::string cli = kCli.string();
    argv.push_back(cli.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(cli.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

CliRun run(const std::vector<std::string>& args) {
  const fs::path log = scratch_path("cli.log");
  const pid_t pid = spawn(args, log);
  CliRun r;
  waitpid(pid, &r.status, 0);
  r.output = read_text(log);
  return r;
}

std::vector<std::string> small(const fs::path& out, const std::string& pairs) {
  // The default preset (quick) at a smaller size.
  return {"generate", "--dataset", out.string(), "--pairs", pairs, "--image-size", "64",
          "--threads", "2"};
}

class GenerateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kCli)) GTEST_SKIP() << kCli << " is not built";
  }
  static void TearDownTestSuite() { seegrasp::expert::test::remove_scratch(); }
};

TEST_F(GenerateCli, WritesADatasetAndAJsonReport) {
  const fs::path out = scratch_path("cli.h5"), json = scratch_path("cli.json");
  std::vector<std::string> args = small(out, "120");
  args.insert(args.end(), {"--seed", "4", "--json", json.string()});
  const CliRun r = run(args);
  ASSERT_EQ(r.exit_code(), 0) << r.output;
  EXPECT_NE(r.output.find("pairs/s"), std::string::npos) << r.output;
  const nlohmann::json report = nlohmann::json::parse(read_text(json));
  EXPECT_GE(report["pairs"].get<int>(), 120);
  EXPECT_GE(report["demos"].get<int>(), 1);
  EXPECT_GT(report["pairs_per_s"].get<double>(), 0.0);
  EXPECT_GT(report["seconds"].get<double>(), 0.0);
  const seegrasp::dataset::Reader reader(out);
  EXPECT_EQ(reader.total_samples(), report["pairs"].get<std::uint64_t>());
  EXPECT_EQ(reader.image_format(), (seegrasp::dataset::ImageFormat{64, 64, 1}));
  EXPECT_EQ(nlohmann::json::parse(reader.env_args())["seed"], 4);
}

TEST_F(GenerateCli, BadOptionsAreClearErrors) {
  const fs::path out = scratch_path("bad.h5");
  struct Case {
    std::vector<std::string> extra;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--ball-radius", "0.05,0.02"}, "--ball-radius"},
      {{"--ball-radius", "0.05"}, "--ball-radius"},
      {{"--channels", "2"}, "--channels"},
      {{"--preset", "huge"}, "--preset"},
      {{"--mode", "literal"}, "--mode"},
      {{"--fov", "190"}, "--fov"},
      {{"--no-such-option"}, "no-such-option"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = small(out, "50");
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    const CliRun r = run(args);
    EXPECT_NE(r.exit_code(), 0) << c.extra[0];
    EXPECT_NE(r.output.find(c.message), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.extra[0];
  }
  const CliRun missing = run(small(scratch_path("nowhere") / "deeper" / "D.h5", "50"));
  EXPECT_NE(missing.exit_code(), 0);
  EXPECT_NE(missing.output.find("does not exist"), std::string::npos) << missing.output;
  const CliRun no_pairs = run({"generate", "--dataset", out.string()});
  EXPECT_NE(no_pairs.exit_code(), 0);
  EXPECT_NE(no_pairs.output.find("--pairs"), std::string::npos) << no_pairs.output;
}

// Starts a long run and waits until its temporary file exists (the run is under way).
pid_t start_long_run(const fs::path& out) {
  const pid_t pid = spawn(small(out, "100000000"), scratch_path("long.log"));
  const fs::path temporary = out.string() + ".tmp-" + std::to_string(pid);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(temporary) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(fs::exists(temporary)) << "the run never started writing";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // some demos in flight
  return pid;
}

TEST_F(GenerateCli, CtrlCStopsCleanlyAndLeavesNothing) {
  const fs::path out = scratch_path("interrupted.h5");
  const pid_t pid = start_long_run(out);
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "status " << status;  // dies of SIGINT, as shells expect
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".tmp-" + std::to_string(pid)));
  EXPECT_NE(read_text(scratch_path("long.log")).find("nothing was written"), std::string::npos);
}

TEST_F(GenerateCli, KilledAtRandomMomentsTheOldFileOrACompleteNewOneIsThere) {
  // A previous dataset sits under the name; runs replacing it are killed at random moments over
  // their whole duration (the final rename included). Whatever the moment, the name holds the old
  // file byte for byte or a complete new one, and a rerun finishes.
  const fs::path out = scratch_path("replaced.h5");
  ASSERT_EQ(run(small(out, "60")).exit_code(), 0);
  const std::string old_bytes = read_text(out);
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path reference = scratch_path("reference.h5");
  ASSERT_EQ(run(small(reference, "600")).exit_code(), 0);
  const double duration =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string new_bytes = read_text(reference);
  std::mt19937_64 rng(std::random_device{}());
  std::uniform_real_distribution<double> moment(0.0, 1.2 * duration);
  int replaced = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const double delay = moment(rng);
    const pid_t pid = spawn(small(out, "600"), scratch_path("killed_run.log"));
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    const std::string now = read_text(out);
    SCOPED_TRACE("killed after " + std::to_string(delay) + " s of a " + std::to_string(duration) +
                 " s run");
    ASSERT_TRUE(now == old_bytes || now == new_bytes) << "a partial file under the final name";
    if (now == new_bytes) {
      ++replaced;
      ASSERT_EQ(run(small(out, "60")).exit_code(), 0);  // put the old file back
      ASSERT_EQ(read_text(out), old_bytes);
    }
  }
  std::printf("4 kills at random moments: %d after the rename, %d before; old or new intact\n",
              replaced, 4 - replaced);
  const CliRun again = run(small(out, "600"));
  ASSERT_EQ(again.exit_code(), 0) << again.output;
  EXPECT_EQ(read_text(out), new_bytes);
}

TEST_F(GenerateCli, AfterKill9ARerunCleansUpAndSucceeds) {
  const fs::path out = scratch_path("killed.h5");
  const pid_t pid = start_long_run(out);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  const fs::path temporary = out.string() + ".tmp-" + std::to_string(pid);
  EXPECT_TRUE(fs::exists(temporary));  // kill -9 leaves the temporary...
  EXPECT_FALSE(fs::exists(out));       // ...and never a half-written file under the name
  const CliRun again = run(small(out, "60"));
  ASSERT_EQ(again.exit_code(), 0) << again.output;
  EXPECT_FALSE(fs::exists(temporary));
  EXPECT_NO_THROW(seegrasp::dataset::Reader{out});
}

}  // namespace
