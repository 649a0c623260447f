#include "seegrasp/train/sample_order.hpp"

#include <numeric>
#include <string>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"

namespace seegrasp::train {

std::uint64_t shuffle_seed(std::uint64_t seed) {
  // A stream of its own, so the permutations do not correlate with the weights drawn from seed.
  std::uint64_t state = seed ^ 0x5368756666ULL;  // "Shuff"
  return splitmix64(state);
}

SampleOrder::SampleOrder(std::uint64_t samples, int batch_size, bool shuffle, std::uint64_t seed)
    : samples_(samples), batch_size_(batch_size), shuffle_(shuffle), seed_(seed) {
  if (samples == 0) throw ConfigError("sample order: the split has no samples");
  if (batch_size < 1) {
    throw ConfigError("sample order: batch_size = " + std::to_string(batch_size) +
                      ": expected >= 1");
  }
  const auto b = static_cast<std::uint64_t>(batch_size);
  steps_per_epoch_ = (samples + b - 1) / b;
}

int SampleOrder::batch_size_at(std::uint64_t step) const {
  const std::uint64_t within = step % steps_per_epoch_;
  const std::uint64_t b = static_cast<std::uint64_t>(batch_size_);
  if (within + 1 < steps_per_epoch_) return batch_size_;
  return static_cast<int>(samples_ - within * b);
}

std::uint64_t SampleOrder::pairs_before(std::uint64_t steps) const {
  const std::uint64_t epochs = steps / steps_per_epoch_;
  const std::uint64_t rest = steps % steps_per_epoch_;
  // Within an epoch every batch before the last is full.
  return epochs * samples_ + rest * static_cast<std::uint64_t>(batch_size_);
}

std::vector<std::uint64_t> SampleOrder::epoch_permutation(std::uint64_t epoch) const {
  std::vector<std::uint64_t> p(samples_);
  std::iota(p.begin(), p.end(), std::uint64_t{0});
  if (!shuffle_) return p;
  Rng rng = Rng::for_item(shuffle_seed(seed_), epoch);
  for (std::uint64_t i = samples_ - 1; i > 0; --i) {
    const std::uint64_t j = rng.below(i + 1);
    std::swap(p[i], p[j]);
  }
  return p;
}

void SampleOrder::batch_positions(std::uint64_t step, std::uint64_t first, std::uint64_t count,
                                  std::vector<std::uint64_t>& out) {
  const auto size = static_cast<std::uint64_t>(batch_size_at(step));
  if (first > size || count > size - first) {
    throw ConfigError("sample order: pairs [" + std::to_string(first) + ", " +
                      std::to_string(first + count) + ") of step " + std::to_string(step) +
                      ", whose batch holds " + std::to_string(size));
  }
  const std::uint64_t epoch = epoch_of(step);
  const std::uint64_t begin =
      (step % steps_per_epoch_) * static_cast<std::uint64_t>(batch_size_) + first;
  out.resize(count);
  if (!shuffle_) {
    std::iota(out.begin(), out.end(), begin);
    return;
  }
  if (epoch != cached_epoch_) {
    cached_ = epoch_permutation(epoch);
    cached_epoch_ = epoch;
  }
  for (std::uint64_t i = 0; i < count; ++i) out[i] = cached_[begin + i];
}

}  // namespace seegrasp::train
