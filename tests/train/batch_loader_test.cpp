// The trainer's one background thread: BatchLoader reads batches ahead into a ring of slots while
// the caller works on the previous one. Its hand-over (mutex, condition variable, slots reused
// lap after lap) is what ThreadSanitizer checks here (tools/test.sh --tsan runs this test).
#include "seegrasp/train/batch_loader.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>
#include <vector>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "train_fixture.hpp"

namespace seegrasp::train {
namespace {

namespace fs = std::filesystem;

class BatchLoaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("seegrasp_batch_loader_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    testing::write_tiny_dataset(dir_ / "tiny.h5", {.side = 32, .demos = 5,
                                                   .distinct_last_target = true});
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// Every sample of the file in a shuffled order, `size` per batch.
std::vector<dataset::SampleRef> all_samples(const dataset::Reader& reader) {
  std::vector<dataset::SampleRef> refs;
  for (const dataset::DemoInfo& d : reader.demos()) {
    for (std::uint32_t i = 0; i < d.num_samples; ++i) refs.push_back({d.demo, i});
  }
  Rng rng(5);
  for (std::size_t i = refs.size(); i > 1; --i) std::swap(refs[i - 1], refs[rng.below(i)]);
  return refs;
}

TEST_F(BatchLoaderTest, BatchesArriveInOrderWithTheirSamplesWhateverTheSlotsAndTheConsumer) {
  const dataset::Reader reader(dir_ / "tiny.h5");
  std::vector<std::uint32_t> demos;
  for (const dataset::DemoInfo& d : reader.demos()) demos.push_back(d.demo);
  const TargetImages targets(reader, demos);
  ASSERT_EQ(targets.distinct(), 2u);
  const std::vector<dataset::SampleRef> refs = all_samples(reader);
  const std::size_t per_batch = 3;
  const std::uint64_t count = 4 * ((refs.size() + per_batch - 1) / per_batch);  // four laps
  const std::size_t bytes = reader.image_format().bytes();

  for (const int slots : {2, 3, 5}) {
    for (const bool slow_consumer : {false, true}) {
      BatchLoader loader(reader, targets, count,
                         [&](std::uint64_t k, LoadedBatch& b) {
                           const std::size_t lap = refs.size();
                           b.step = k;
                           b.first = 0;
                           b.refs.clear();
                           for (std::size_t j = 0; j < per_batch; ++j) {
                             b.refs.push_back(refs[(k * per_batch + j) % lap]);
                           }
                           b.global_size = b.refs.size();
                         },
                         slots);
      std::vector<std::uint8_t> expected(per_batch * bytes);
      std::vector<float> expected_labels(per_batch * 4);
      for (std::uint64_t k = 0; k < count; ++k) {
        const LoadedBatch& b = loader.next();
        ASSERT_EQ(b.step, k);
        ASSERT_EQ(b.size(), per_batch);
        reader.read_samples(b.refs, expected, expected_labels);
        EXPECT_EQ(b.images, expected) << "batch " << k << ", " << slots << " slots";
        EXPECT_EQ(b.raw_labels, expected_labels) << "batch " << k;
        for (std::size_t i = 0; i < per_batch; ++i) {
          EXPECT_EQ(b.current[i].data, b.images.data() + i * bytes);
        }
        // One shared target view unless the batch mixes in the last demo's other target.
        const bool mixed = std::any_of(b.refs.begin(), b.refs.end(), [&](const auto& r) {
          return targets.of(r.demo).data != targets.of(b.refs[0].demo).data;
        });
        EXPECT_EQ(b.target.size(), mixed ? per_batch : 1u);
        if (slow_consumer) std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      EXPECT_THROW(loader.next(), Error);
    }
  }
}

TEST_F(BatchLoaderTest, StopsCleanlyWhileReadingAheadAndPassesOnTheLoadersError) {
  const dataset::Reader reader(dir_ / "tiny.h5");
  std::vector<std::uint32_t> demos;
  for (const dataset::DemoInfo& d : reader.demos()) demos.push_back(d.demo);
  const TargetImages targets(reader, demos);
  // Destroyed after one batch, with the thread blocked on a full ring.
  {
    BatchLoader loader(reader, targets, 1000,
                       [&](std::uint64_t k, LoadedBatch& b) {
                         b.step = k;
                         b.refs.assign(2, dataset::SampleRef{demos[0], 0});
                         b.global_size = 2;
                       },
                       3);
    EXPECT_EQ(loader.next().step, 0u);
  }
  // A plan that fails on batch 4: next() rethrows it there, in the caller's thread.
  BatchLoader failing(reader, targets, 10,
                      [&](std::uint64_t k, LoadedBatch& b) {
                        if (k == 4) throw FormatError("planned failure at batch 4");
                        b.step = k;
                        b.refs.assign(1, dataset::SampleRef{demos[1], 1});
                        b.global_size = 1;
                      },
                      2);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(failing.next().step, static_cast<std::uint64_t>(k));
  EXPECT_THROW(failing.next(), FormatError);
}

}  // namespace
}  // namespace seegrasp::train
