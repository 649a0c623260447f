// The reader's containment started from many threads at once. The checker used to be a fork()
// of the calling process without exec: a lock another thread held at that moment (the
// allocator's, libhdf5's, the sanitizers') stayed held forever in the child, which then hung
// until its time limit (120 s) and the file was refused. Under AddressSanitizer three copies of
// one test at once hung one time in 60. The checker is now a program of its own (posix_spawn):
// 1000 opens from 8 threads, with other threads reading through HDF5 and allocating beside them,
// must all succeed. Runs under ASan and ThreadSanitizer too (labels: threads).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "read_everything.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::dataset {
namespace {
namespace fs = std::filesystem;

TEST(DatasetReaderIsolation, OpensFromEightThreadsAThousandTimesWithoutAHang) {
  testing::TempDir dir;
  const fs::path path = dir.path() / "d.h5";
  testing::write_dataset(path, testing::small_config(8, 1), 3, 4);
  const std::string bytes = testing::file_bytes(path);

  // Beside the openers: a reader in this process reading samples through the HDF5 lock, and a
  // thread that allocates without pause (holding the allocator's locks as often as it can).
  std::atomic<bool> stop{false};
  const Reader resident(path, {.cache_bytes = 0, .isolate = false});
  std::thread hdf5_user([&] {
    std::vector<std::uint8_t> target(resident.image_format().bytes());
    while (!stop) resident.read_target_image(resident.demos().front().demo, target);
  });
  std::thread allocator([&] {
    while (!stop) {
      std::vector<std::string> churn(64, std::string(100, 'x'));
      churn.back()[0] = 'y';
    }
  });

  constexpr int kThreads = 8;
  constexpr int kOpensPerThread = 125;
  // A hang would show as the checker's time limit: a refusal naming it, long before ctest's.
  ReaderOptions options;
  options.isolation_timeout_s = 60.0;
  std::atomic<int> opened{0};
  std::atomic<int> failed{0};
  std::vector<std::string> first_failure(kThreads);
  std::vector<std::thread> openers;
  for (int t = 0; t < kThreads; ++t) {
    openers.emplace_back([&, t] {
      for (int i = 0; i < kOpensPerThread; ++i) {
        try {
          // Half of them hand the checker a file image on its standard input.
          if (i % 2 == 0) {
            const Reader reader(path, options);
          } else {
            const Reader reader = Reader::from_memory(bytes, "memory.h5", options);
          }
          opened.fetch_add(1);
        } catch (const Error& e) {
          if (failed.fetch_add(1) == 0 || first_failure[t].empty()) first_failure[t] = e.what();
        }
      }
    });
  }
  for (auto& o : openers) o.join();
  stop = true;
  hdf5_user.join();
  allocator.join();
  EXPECT_EQ(failed.load(), 0);
  for (const std::string& f : first_failure) EXPECT_TRUE(f.empty()) << f;
  EXPECT_EQ(opened.load(), kThreads * kOpensPerThread);
}

}  // namespace
}  // namespace seegrasp::dataset
