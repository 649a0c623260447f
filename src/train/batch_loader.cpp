#include "seegrasp/train/batch_loader.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>

#include "seegrasp/core/error.hpp"

namespace seegrasp::train {

// ---- TargetImages -------------------------------------------------------------------------------

TargetImages::TargetImages(const dataset::Reader& reader, std::span<const std::uint32_t> demos)
    : format_(reader.image_format()) {
  std::vector<std::uint8_t> image(format_.bytes());
  for (const std::uint32_t demo : demos) {
    reader.read_target_image(demo, image);
    // Linear search: datasets hold one distinct target (the paper's disc) or a handful.
    std::uint32_t index = 0;
    while (index < images_.size() && images_[index] != image) ++index;
    if (index == images_.size()) images_.push_back(image);
    of_demo_.emplace_back(demo, index);
  }
  std::sort(of_demo_.begin(), of_demo_.end());
  // Views only once the vector of images stops growing (their data pointers are stable now).
  for (const auto& im : images_) {
    views_.push_back({im.data(), format_.height, format_.width, format_.channels, 0});
  }
}

const nn::ImageView& TargetImages::of(std::uint32_t demo) const {
  const auto it = std::lower_bound(of_demo_.begin(), of_demo_.end(),
                                   std::make_pair(demo, std::uint32_t{0}));
  if (it == of_demo_.end() || it->first != demo) {
    throw ConfigError("target images: demo_" + std::to_string(demo) + " was not loaded");
  }
  return views_[it->second];
}

// ---- BatchLoader ---------------------------------------------------------------------------------

BatchLoader::BatchLoader(const dataset::Reader& reader, const TargetImages& targets,
                         std::uint64_t count, Plan plan, int slots)
    : reader_(reader), targets_(targets), count_(count), plan_(std::move(plan)) {
  // The consumer holds one slot while it works on its batch; the loader needs another.
  if (slots < 2) {
    throw ConfigError("batch loader: slots = " + std::to_string(slots) + ": expected >= 2");
  }
  slots_.resize(static_cast<std::size_t>(slots));
  thread_ = std::thread([this] { run(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void BatchLoader::fill(LoadedBatch& batch, std::uint64_t k) {
  plan_(k, batch);
  const std::size_t n = batch.refs.size();
  const auto format = reader_.image_format();
  const std::size_t bytes = format.bytes();
  // resize() keeps the capacity: after the first lap over the slots nothing is allocated.
  batch.images.resize(n * bytes);
  batch.raw_labels.resize(n * 4);
  reader_.read_samples(batch.refs, batch.images, batch.raw_labels);
  batch.labels.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::memcpy(batch.labels[i].data(), batch.raw_labels.data() + 4 * i, 4 * sizeof(float));
  }
  batch.yaw_labels.resize(reader_.has_yaw() ? n : 0);
  for (std::size_t i = 0; i < batch.yaw_labels.size(); ++i) {
    const dataset::SampleRef& ref = batch.refs[i];
    batch.yaw_labels[i] = reader_.yaw_actions(ref.demo)[ref.index];
  }
  batch.current.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    batch.current[i] = {batch.images.data() + i * bytes, format.height, format.width,
                        format.channels, 0};
  }
  // One shared target when every pair has the same one (the usual case), else one per pair.
  const nn::ImageView* shared = n > 0 ? &targets_.of(batch.refs[0].demo) : nullptr;
  bool same = true;
  for (std::size_t i = 1; i < n && same; ++i) {
    same = targets_.of(batch.refs[i].demo).data == shared->data;
  }
  if (same) {
    batch.target.assign(shared ? 1 : 0, shared ? *shared : nn::ImageView{});
  } else {
    batch.target.resize(n);
    for (std::size_t i = 0; i < n; ++i) batch.target[i] = targets_.of(batch.refs[i].demo);
  }
}

void BatchLoader::run() {
  const std::uint64_t slots = slots_.size();
  for (std::uint64_t k = 0; k < count_; ++k) {
    {
      // Slot k % slots is free once the consumer has moved past batch k - slots (it holds the
      // batch next() returned last until it calls next() again).
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [&] { return stop_ || k + 1 < consumed_ + slots || k < slots; });
      if (stop_) return;
    }
    try {
      fill(slots_[k % slots], k);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      changed_.notify_all();
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      produced_ = k + 1;
    }
    changed_.notify_all();
  }
}

const LoadedBatch& BatchLoader::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (consumed_ >= count_) throw Error("batch loader: all " + std::to_string(count_) +
                                       " batches were already handed out");
  const auto start = std::chrono::steady_clock::now();
  changed_.wait(lock, [&] { return produced_ > consumed_ || error_ != nullptr; });
  wait_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // A batch read before the failure is still good; the error surfaces at the batch it hit.
  if (produced_ <= consumed_) std::rethrow_exception(error_);
  const LoadedBatch& batch = slots_[consumed_ % slots_.size()];
  ++consumed_;
  lock.unlock();
  changed_.notify_all();
  return batch;
}

}  // namespace seegrasp::train
