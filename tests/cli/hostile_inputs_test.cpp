// Hostile inputs through the command line: every class of tools/make_hostile_inputs.py (deep
// JSON, FIFOs, virtual datasets and links that bring in data the file does not hold, bad states,
// changed models, metadata that would flood a message, image bombs, truncated images, device and
// folder outputs, negative counts) run through the subcommands that read it. Each must end with
// exit status 1 (refused) or 2 (usage), a message naming the problem, at most 512 MB of memory
// and 10 s, never a signal. The fixtures are generated from valid files on every run, not kept
// as blobs. Prints the table the closing note of the hostile-input work reports.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/model.hpp"
#include "synthetic_dataset.hpp"

extern char** environ;

namespace seegrasp {
namespace {

namespace fs = std::filesystem;

constexpr double kMaxSeconds = 10.0;
constexpr long kMaxRssKib = 512 * 1024;
const fs::path kPhoto = "/usr/share/doc/opencv-doc/examples/data/HappyFish.jpg";

struct Outcome {
  bool signalled = false;
  bool timed_out = false;
  int code = 0;        // exit status, or the signal
  long rss_kib = 0;    // peak resident memory of the process
  double seconds = 0;  // wall time
  std::string output;  // stdout and stderr
};

// The peak resident memory of process `pid` so far (kB, VmHWM), 0 if it cannot be read. The
// child's own memory: wait4's ru_maxrss would also count the RSS of this test process, which a
// spawned child inherits at exec.
long peak_rss_kib(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  }
  return 0;
}

// Runs `argv` (the CLI's arguments), output to a file, killed after 30 s; its peak RSS sampled
// every few milliseconds while it runs.
Outcome run(const std::vector<std::string>& arguments, const fs::path& log) {
  // SEEGRASP_CLI_UNDER_TEST runs another build's binary through the same cases (how the
  // before/after table in docs/security.md was taken).
  const char* other = std::getenv("SEEGRASP_CLI_UNDER_TEST");
  std::vector<std::string> words{other != nullptr && *other != 0 ? other : SEEGRASP_CLI};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  Outcome o;
  pid_t pid = -1;
  const auto start = std::chrono::steady_clock::now();
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    o.signalled = true;
    o.output = "posix_spawn failed";
    return o;
  }
  int status = 0;
  rusage usage{};
  for (;;) {
    o.rss_kib = std::max(o.rss_kib, peak_rss_kib(pid));
    const pid_t done = ::wait4(pid, &status, WNOHANG, &usage);
    if (done == pid) break;
    if (std::chrono::steady_clock::now() - start > std::chrono::seconds(30) && !o.timed_out) {
      o.timed_out = true;
      ::kill(pid, SIGKILL);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (o.rss_kib == 0) o.rss_kib = usage.ru_maxrss;  // ended before the first sample
  o.signalled = WIFSIGNALED(status);
  o.code = o.signalled ? WTERMSIG(status) : WEXITSTATUS(status);
  std::ifstream in(log, std::ios::binary);
  o.output.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return o;
}

std::string describe(const Outcome& o) {
  char text[64];
  std::snprintf(text, sizeof text, "%s %d, %.0f MB, %.1f s",
                o.timed_out ? "killed" : o.signalled ? "signal" : "exit", o.code,
                static_cast<double>(o.rss_kib) / 1024.0, o.seconds);
  return text;
}

class HostileInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::system("/usr/bin/python3 -c 'import h5py, numpy' 2>/dev/null") != 0) {
      GTEST_SKIP() << "python3-h5py and python3-numpy are needed (tools/install_deps.sh ci)";
    }
    if (!fs::exists(kPhoto)) GTEST_SKIP() << kPhoto << " missing (tools/install_deps.sh ci)";
    // 64 px: the quick network's smallest input, so that train takes the good file.
    dataset::testing::write_dataset(good_, dataset::testing::small_config(64, 1), 3, 4);
    nn::save_model(nn::Model::random(nn::Architecture::quick(), 5), model_);
    const std::string command = std::string("/usr/bin/python3 ") + SEEGRASP_SOURCE_DIR +
                                "/tools/make_hostile_inputs.py --dataset " + good_.string() +
                                " --model " + model_.string() + " --photo " + kPhoto.string() +
                                " --out " + (dir_ / "hostile").string();
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    std::ifstream in(dir_ / "hostile/manifest.json");
    manifest_ = nlohmann::json::parse(in);
  }

  // Checks one outcome against the rules; returns whether it kept them.
  bool keeps_the_rules(const nlohmann::json& c, const std::vector<std::string>& argv,
                       const Outcome& o) const {
    const std::string what = c["name"].get<std::string>() + ": seegrasp " + argv[0];
    EXPECT_FALSE(o.signalled || o.timed_out) << what << ": " << describe(o) << "\n" << o.output;
    EXPECT_LE(o.seconds, kMaxSeconds) << what;
    EXPECT_LE(o.rss_kib, kMaxRssKib) << what;
    EXPECT_LT(o.output.size(), 64u * 1024) << what << ": a message of " << o.output.size()
                                           << " bytes";
    if (c.value("succeeds", false)) {
      EXPECT_EQ(o.code, 0) << what << "\n" << o.output;
    } else {
      const int expected = c.value("usage", false) ? 2 : 1;
      EXPECT_EQ(o.code, expected) << what << "\n" << o.output;
    }
    const std::string fragment = c["names"].get<std::string>();
    EXPECT_NE(o.output.find(fragment), std::string::npos)
        << what << ": [" << fragment << "] not in:\n"
        << o.output.substr(0, 2000);
    if (c.value("no_raw_escape", false)) {
      EXPECT_EQ(o.output.find('\x1b'), std::string::npos) << what << ": a raw ESC reached the terminal";
      EXPECT_EQ(o.output.find('\x07'), std::string::npos) << what << ": a raw BEL reached the terminal";
    }
    return !o.signalled && !o.timed_out && o.seconds <= kMaxSeconds && o.rss_kib <= kMaxRssKib;
  }

  dataset::testing::TempDir dir_;
  fs::path good_ = dir_ / "good.h5";
  fs::path model_ = dir_ / "model.safetensors";
  nlohmann::json manifest_;
};

TEST_F(HostileInputs, EveryClassIsRefusedByNameWithinBoundsNeverASignal) {
  // A binary that replaces devices (as seegrasp before 1.0 did, run as root) leaves a regular
  // file here; the case could not tell a refusal from a success then.
  struct stat before {};
  ASSERT_TRUE(::stat("/dev/full", &before) == 0 && S_ISCHR(before.st_mode))
      << "/dev/full is not a character device on this machine (restore it: mknod -m 666 "
         "/dev/full c 1 7)";
  std::printf("[ hostile inputs ] %-30s %-12s %-9s %s\n", "case", "class", "command", "outcome");
  int runs = 0;
  for (const auto& c : manifest_) {
    for (const auto& argv_json : c["runs"]) {
      const std::vector<std::string> argv = argv_json.get<std::vector<std::string>>();
      const Outcome o = run(argv, dir_ / "out.log");
      keeps_the_rules(c, argv, o);
      std::printf("[ hostile inputs ] %-30s %-12s %-9s %s\n", c["name"].get<std::string>().c_str(),
                  c["class"].get<std::string>().c_str(), argv[0].c_str(), describe(o).c_str());
      ++runs;
    }
  }
  EXPECT_GE(runs, 40);
  // The device node is still one: the atomic replace never renamed a file onto it.
  struct stat st {};
  ASSERT_EQ(::stat("/dev/full", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
}

// A run started on one dataset, resumed on a copy whose every image was inverted (labels, splits
// and configuration unchanged): refused.
TEST_F(HostileInputs, ResumeRefusesADatasetWhoseImagesChanged) {
  const nlohmann::json* c = nullptr;
  for (const auto& item : manifest_) {
    if (item["name"] == "resume_on_inverted_images") c = &item;
  }
  ASSERT_NE(c, nullptr);
  const fs::path data = dir_ / "resumed.h5";
  fs::copy_file((*c)["resume_from"].get<std::string>(), data);
  const std::vector<std::string> train = {"train", "--dataset", data.string(), "--out",
                                          (dir_ / "run").string(), "--preset", "quick",
                                          "--steps", "1", "--threads", "1"};
  const Outcome first = run(train, dir_ / "first.log");
  ASSERT_EQ(first.code, 0) << first.output;
  fs::copy_file((*c)["dataset"].get<std::string>(), data, fs::copy_options::overwrite_existing);
  std::vector<std::string> resume = train;
  resume.push_back("--resume");
  const Outcome o = run(resume, dir_ / "resume.log");
  keeps_the_rules(*c, resume, o);
  std::printf("[ hostile inputs ] %-30s %-12s %-9s %s\n", "resume_on_inverted_images",
              "substitution", "train", describe(o).c_str());
}

}  // namespace
}  // namespace seegrasp
