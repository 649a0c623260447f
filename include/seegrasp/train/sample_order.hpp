#pragma once
// Which training samples make up the global batch of each step.
//
// Positions 0..n-1 are the split's samples in file order (dataset::SampleIndex). Epoch e visits
// them in the order perm_e and cuts it into ceil(n / B) batches: B positions each, the last batch
// of an epoch holding the remainder (as torch's DataLoader with drop_last=False). Step s is batch
// s mod steps_per_epoch of epoch s / steps_per_epoch. Without shuffling perm_e is the identity;
// with it perm_e is a Fisher-Yates shuffle (i from n-1 down to 1: swap(p[i], p[below(i + 1)]))
// drawn from Rng::for_item(shuffle_seed(seed), e). So the samples of step s depend on
// (n, B, shuffle, seed, s) only: not on the thread count, the number of ranks or on where a run
// was interrupted and resumed.
#include <cstdint>
#include <vector>

namespace seegrasp::train {

// The stream that seeds the epoch permutations, derived from the run's seed.
std::uint64_t shuffle_seed(std::uint64_t seed);

class SampleOrder {
 public:
  // Throws ConfigError if samples == 0 or batch_size < 1.
  SampleOrder(std::uint64_t samples, int batch_size, bool shuffle, std::uint64_t seed);

  std::uint64_t samples() const { return samples_; }
  int batch_size() const { return batch_size_; }
  std::uint64_t steps_per_epoch() const { return steps_per_epoch_; }
  // Epoch (from 0) of step s.
  std::uint64_t epoch_of(std::uint64_t step) const { return step / steps_per_epoch_; }
  // Pairs in the global batch of step s (B, or the epoch's remainder).
  int batch_size_at(std::uint64_t step) const;
  // Pairs in steps [0, steps).
  std::uint64_t pairs_before(std::uint64_t steps) const;

  // The permutation of epoch e (n positions).
  std::vector<std::uint64_t> epoch_permutation(std::uint64_t epoch) const;

  // Positions [first, first + count) of the global batch of step s into `out` (resized). A rank
  // of a data-parallel run asks for its slice only. Keeps the last epoch's permutation, so
  // consecutive calls cost O(count); not thread-safe (one caller per object).
  // Throws ConfigError if the range is outside the batch.
  void batch_positions(std::uint64_t step, std::uint64_t first, std::uint64_t count,
                       std::vector<std::uint64_t>& out);

 private:
  std::uint64_t samples_;
  int batch_size_;
  bool shuffle_;
  std::uint64_t seed_;
  std::uint64_t steps_per_epoch_;
  std::uint64_t cached_epoch_ = ~std::uint64_t{0};
  std::vector<std::uint64_t> cached_;
};

}  // namespace seegrasp::train
