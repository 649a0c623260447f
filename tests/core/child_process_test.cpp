#include "seegrasp/core/child_process.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <thread>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/warning.hpp"

namespace seegrasp {
namespace {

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

TEST(ChildProcess, RunsTheWorkInAnotherProcess) {
  int touched = 0;
  const pid_t parent = ::getpid();
  run_in_child(
      [&] {
        if (::getpid() == parent) throw Error("ran in the parent");
        touched = 1;  // the child's copy
      },
      "work");
  EXPECT_EQ(touched, 0);
}

TEST(ChildProcess, CarriesTheExceptionsTypeAndMessage) {
  EXPECT_EQ(message_of<FileError>([] { run_in_child([] { throw FileError("a: gone"); }, "a"); }),
            "a: gone");
  EXPECT_EQ(message_of<FormatError>(
                [] { run_in_child([] { throw FormatError("b: bad byte 7"); }, "b"); }),
            "b: bad byte 7");
  EXPECT_EQ(message_of<ConfigError>(
                [] { run_in_child([] { throw ConfigError("c.field = 1: expected 2"); }, "c"); }),
            "c.field = 1: expected 2");
  EXPECT_EQ(message_of<Error>([] { run_in_child([] { throw std::runtime_error("d"); }, "d"); }),
            "d");
}

TEST(ChildProcess, ACrashInTheChildIsAFormatErrorNamingTheSignal) {
  const std::string segv = message_of<FormatError>([] {
    run_in_child([] { std::raise(SIGSEGV); }, "corrupt.h5");
  });
  EXPECT_NE(segv.find("corrupt.h5: the child process that checked it was killed by signal 11 "
                      "(SIGSEGV)"),
            std::string::npos)
      << segv;
  const std::string abort = message_of<FormatError>([] { run_in_child([] { std::abort(); }, "x"); });
  EXPECT_NE(abort.find("SIGABRT"), std::string::npos) << abort;
  // A child that ends without reporting (exit() from inside a library) is refused too.
  const std::string quit = message_of<FormatError>([] { run_in_child([] { ::_exit(3); }, "y"); });
  EXPECT_NE(quit.find("ended without a result (exit status 3)"), std::string::npos) << quit;
}

TEST(ChildProcess, KillsAChildThatRunsPastItsTimeout) {
  const auto start = std::chrono::steady_clock::now();
  const std::string m = message_of<FormatError>([] {
    run_in_child(
        [] {
          for (;;) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        },
        "loops.h5", {.timeout_s = 0.3});
  });
  EXPECT_NE(m.find("loops.h5: checking it in a child process took longer than 0.3 s"),
            std::string::npos)
      << m;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20));
  EXPECT_THROW(run_in_child([] {}, "z", {.timeout_s = 0.0}), ConfigError);
}

// The caller's lock is held while forking, so no other thread is half-way through what it guards
// in the child's copy, and released in both processes.
TEST(ChildProcess, ReleasesTheLockHeldAcrossTheForkInBothProcesses) {
  std::mutex mutex;
  std::unique_lock<std::mutex> lock(mutex);
  run_in_child(
      [&] {
        if (!mutex.try_lock()) throw Error("the child's copy of the lock is still held");
      },
      "locked", {}, &lock);
  EXPECT_FALSE(lock.owns_lock());
  EXPECT_TRUE(mutex.try_lock());
  mutex.unlock();
}

TEST(ChildProcess, WorksWhileOtherThreadsRunAndDropsTheChildsWarnings) {
  std::atomic<bool> stop{false};
  std::atomic<long> spins{0};
  std::thread busy([&] {
    while (!stop) spins.fetch_add(1, std::memory_order_relaxed);
  });
  const std::string log = ::testing::TempDir() + "/child_warnings_" + std::to_string(::getpid());
  const WarningHandler previous = set_warning_handler([&](const std::string& m) {
    std::ofstream(log, std::ios::app) << m << "\n";
  });
  for (int i = 0; i < 20; ++i) {
    run_in_child([] { warn("from the child"); }, "busy");
  }
  warn("from the parent");
  set_warning_handler(previous);
  stop = true;
  busy.join();
  std::ifstream in(log);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(all, "from the parent\n");
  std::remove(log.c_str());
}

}  // namespace
}  // namespace seegrasp
