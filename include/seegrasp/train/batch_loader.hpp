#pragma once
// Streams training and validation batches from a dataset file with one background thread.
//
// The loader thread is the only thread of the trainer that reads the file (HDF5 calls hold a
// process-wide lock anyway); it fills a ring of `slots` batches allocated once and reused, so
// after the first lap nothing is allocated and the step that consumes batch k overlaps with the
// reading and inflating of batches k+1 .. k+slots-1.
//
// Target images: every demo stores its own target image, but the paper's target is the same
// disc in all of them. TargetImages keeps one copy of each distinct image (compared byte for
// byte) and the batches point at those copies, so a batch whose pairs all have the same target
// passes it once and nn::TrainingSession runs the target branch once for the whole batch
// (its gradient is the sum over the pairs: exact).
#include <array>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/nn/image.hpp"
#include "seegrasp/nn/training_session.hpp"

namespace seegrasp::train {

// The distinct target images of a set of demos.
class TargetImages {
 public:
  // Reads the target image of every demo in `demos` (one at a time; memory holds only the
  // distinct ones). Throws as dataset::Reader::read_target_image (FormatError naming the demo).
  TargetImages(const dataset::Reader& reader, std::span<const std::uint32_t> demos);

  std::size_t distinct() const { return images_.size(); }
  // The view of `demo`'s target. Throws ConfigError for a demo that was not given.
  const nn::ImageView& of(std::uint32_t demo) const;

 private:
  dataset::ImageFormat format_;
  std::vector<std::vector<std::uint8_t>> images_;  // distinct images
  std::vector<nn::ImageView> views_;               // one per distinct image
  std::vector<std::pair<std::uint32_t, std::uint32_t>> of_demo_;  // (demo, image), sorted
};

// One batch, or a rank's slice of one: pairs [first, first + size()) of the global batch of
// `step`, whose full size is `global_size`.
struct LoadedBatch {
  std::uint64_t step = 0;  // training step, or the validation batch's index
  std::uint64_t first = 0;
  std::uint64_t global_size = 0;
  std::vector<dataset::SampleRef> refs;
  std::vector<std::uint8_t> images;          // size() x H x W x C bytes, sample after sample
  std::vector<float> raw_labels;             // size() x 4, as read
  std::vector<std::array<float, 4>> labels;  // the same, as the session takes them
  std::vector<float> yaw_labels;             // size() yaw labels; empty without yaw
  std::vector<nn::ImageView> current;        // views into images
  std::vector<nn::ImageView> target;         // 1 view (all pairs share it) or size() views

  std::size_t size() const { return refs.size(); }
  nn::TrainingBatch view() const { return {current, target, labels, yaw_labels}; }
};

class BatchLoader {
 public:
  // Which samples batch k (0 <= k < count) holds: fills refs, step, first and global_size.
  // Called on the loader thread only, in increasing k.
  using Plan = std::function<void(std::uint64_t k, LoadedBatch& batch)>;

  // Starts the loader thread on batches 0 .. count-1. `reader` and `targets` must outlive the
  // loader. `slots` >= 2 batches are allocated: the one the caller works on and those read ahead.
  // Throws ConfigError if slots < 2.
  BatchLoader(const dataset::Reader& reader, const TargetImages& targets, std::uint64_t count,
              Plan plan, int slots);
  // Stops the thread (waits for the read in progress).
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  // The next batch, in order; valid until the following next() call or the destructor. Blocks
  // while the loader is behind. Rethrows what the loader thread threw (FormatError naming the
  // demo and sample for a corrupt chunk). Throws Error when called after the last batch.
  const LoadedBatch& next();

  // Seconds next() spent waiting for the loader so far: ~0 when the loader keeps up.
  double wait_seconds() const { return wait_s_; }

 private:
  void run();
  void fill(LoadedBatch& batch, std::uint64_t k);

  const dataset::Reader& reader_;
  const TargetImages& targets_;
  const std::uint64_t count_;
  Plan plan_;
  std::vector<LoadedBatch> slots_;

  std::mutex mutex_;
  std::condition_variable changed_;
  std::uint64_t produced_ = 0;  // batches filled so far
  std::uint64_t consumed_ = 0;  // batches handed out by next() so far
  bool stop_ = false;
  std::exception_ptr error_;
  double wait_s_ = 0.0;
  std::thread thread_;
};

}  // namespace seegrasp::train
