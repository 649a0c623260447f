#include "seegrasp/core/helper_process.hpp"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "seegrasp/core/error.hpp"

namespace seegrasp {
namespace {

const std::filesystem::path kHelper = SEEGRASP_BINARY_DIR "/tests/core_test_helper";

template <typename E, typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no exception";
}

void run(const std::string& mode, const std::string& what = "input",
         HelperProcessOptions options = {}) {
  run_helper(kHelper, {mode}, what, options);
}

TEST(HelperProcess, ReturnsWhenTheWorkSucceeds) { EXPECT_NO_THROW(run("ok")); }

TEST(HelperProcess, CarriesTheExceptionsTypeAndMessage) {
  EXPECT_EQ(message_of<FileError>([] { run("file"); }), "a: gone");
  EXPECT_EQ(message_of<FormatError>([] { run("format"); }), "b: bad byte 7");
  EXPECT_EQ(message_of<ConfigError>([] { run("config"); }), "c.field = 1: expected 2");
  EXPECT_EQ(message_of<Error>([] { run("runtime"); }), "d");
}

TEST(HelperProcess, ACrashIsAFormatErrorNamingTheSignal) {
  const std::string segv = message_of<FormatError>([] { run("segv", "corrupt.h5"); });
  // Under AddressSanitizer the helper's crash is ASan's report and exit status instead.
#if !defined(__SANITIZE_ADDRESS__)
  EXPECT_NE(segv.find("corrupt.h5: the process that checked it was killed by signal 11 (SIGSEGV)"),
            std::string::npos)
      << segv;
  const std::string abort = message_of<FormatError>([] { run("abort"); });
  EXPECT_NE(abort.find("SIGABRT"), std::string::npos) << abort;
#else
  EXPECT_NE(segv.find("corrupt.h5: the process that checked it"), std::string::npos) << segv;
#endif
  // A helper that ends without reporting (exit() from inside a library) is refused too.
  const std::string quit = message_of<FormatError>([] { run("exit3", "y"); });
  EXPECT_NE(quit.find("y: the process that checked it ended without a result (exit status 3)"),
            std::string::npos)
      << quit;
}

TEST(HelperProcess, KillsAHelperThatRunsPastItsTimeout) {
  const auto start = std::chrono::steady_clock::now();
  const std::string m =
      message_of<FormatError>([] { run("loop", "loops.h5", {.timeout_s = 0.3}); });
  EXPECT_NE(m.find("loops.h5: checking it in a separate process took longer than 0.3 s"),
            std::string::npos)
      << m;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20));
  EXPECT_THROW(run("ok", "z", {.timeout_s = 0.0}), ConfigError);
}

TEST(HelperProcess, AProgramThatCannotBeStartedIsAFileErrorNamingIt) {
  const std::string m = message_of<FileError>(
      [] { run_helper("/nonexistent/checker", {}, "d.h5"); });
  EXPECT_NE(m.find("d.h5: cannot start the checker \"/nonexistent/checker\": No such file"),
            std::string::npos)
      << m;
}

TEST(HelperProcess, PassesTheArgumentsAndTheStandardInput) {
  EXPECT_EQ(message_of<FormatError>(
                [] { run_helper(kHelper, {"args", "a b", "", "--x=1"}, "in"); }),
            "[a b][][--x=1]");
  const int fd = ::memfd_create("helper_process_test", MFD_CLOEXEC);
  ASSERT_GE(fd, 0);
  const std::string bytes = "hello\nworld";
  ASSERT_EQ(::write(fd, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  ASSERT_EQ(::lseek(fd, 0, SEEK_SET), 0);
  EXPECT_EQ(message_of<FormatError>([&] { run("stdin", "in", {.stdin_fd = fd}); }),
            "stdin: hello\nworld");
  ::close(fd);
  // Without one, the standard input is empty.
  EXPECT_EQ(message_of<FormatError>([] { run("stdin"); }), "stdin: ");
}

TEST(HelperProcess, TheHelperGetsNoDescriptorOfTheCallersButTheStandardStreams) {
  std::FILE* open_file = std::tmpfile();  // not close-on-exec
  ASSERT_NE(open_file, nullptr);
  EXPECT_NO_THROW(run("fds"));
  std::fclose(open_file);
}

// What the forked child of the earlier design could not survive: another thread holding a lock
// (here the allocator's and a mutex of ours, constantly) at the moment the helper starts. Eight
// threads start helpers at once, 25 each, while two more allocate and lock without pause.
TEST(HelperProcess, StartsFromManyThreadsWhileOthersHoldLocks) {
  std::atomic<bool> stop{false};
  std::mutex busy_mutex;
  std::vector<std::thread> busy;
  for (int t = 0; t < 2; ++t) {
    busy.emplace_back([&] {
      while (!stop) {
        const std::lock_guard<std::mutex> lock(busy_mutex);
        std::vector<char> churn(4096);
        churn[0] = 1;
      }
    });
  }
  std::atomic<int> done{0};
  std::vector<std::thread> callers;
  for (int t = 0; t < 8; ++t) {
    callers.emplace_back([&] {
      for (int i = 0; i < 25; ++i) {
        try {
          run(i % 2 == 0 ? "ok" : "format");
          done.fetch_add(1);
        } catch (const FormatError&) {
          done.fetch_add(1);
        }
      }
    });
  }
  for (auto& c : callers) c.join();
  stop = true;
  for (auto& b : busy) b.join();
  EXPECT_EQ(done.load(), 200);
}

// The helper shares the caller's standard error; its warnings repeat what its report says.
TEST(HelperProcess, DropsTheHelpersWarnings) {
  const std::string log = ::testing::TempDir() + "/helper_stderr_" + std::to_string(::getpid());
  std::fflush(stderr);
  const int saved = ::dup(STDERR_FILENO);
  std::FILE* capture = std::fopen(log.c_str(), "w");
  ASSERT_NE(capture, nullptr);
  ::dup2(::fileno(capture), STDERR_FILENO);
  run("warn");
  std::fflush(stderr);
  ::dup2(saved, STDERR_FILENO);
  ::close(saved);
  std::fclose(capture);
  std::ifstream in(log);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(all.find("from the helper"), std::string::npos) << all;
  std::remove(log.c_str());
}

}  // namespace
}  // namespace seegrasp
