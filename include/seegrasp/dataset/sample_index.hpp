#pragma once
// The samples of one split in file order: the demos in the order of mask/<split>, then each demo's
// samples 0..N-1. Position k of this sequence is what the trainer's `--no-shuffle` mode reads at
// step k; a shuffled trainer permutes positions with seegrasp::Rng and maps them through here.
// Costs 8 bytes per demo, not per sample.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "seegrasp/dataset/reader.hpp"

namespace seegrasp::dataset {

class SampleIndex {
 public:
  // The samples of split `split` of `reader`. Throws ConfigError for an unknown split.
  SampleIndex(const Reader& reader, std::string_view split);
  // The samples of `demos` (demo indices, in this order) of `reader`. Throws ConfigError for a
  // demo that is not in the file.
  SampleIndex(const Reader& reader, std::vector<std::uint32_t> demos);

  std::uint64_t size() const { return offsets_.back(); }
  bool empty() const { return size() == 0; }
  const std::vector<std::uint32_t>& demos() const { return demos_; }

  // The sample at position k (< size()); O(log demos). Throws ConfigError if k >= size().
  SampleRef operator[](std::uint64_t k) const;
  // Positions [first, first + count) into `out` (resized to count): a --no-shuffle batch.
  void range(std::uint64_t first, std::size_t count, std::vector<SampleRef>& out) const;
  // Every sample, in order (8 bytes a sample).
  std::vector<SampleRef> all() const;

 private:
  std::vector<std::uint32_t> demos_;
  std::vector<std::uint64_t> offsets_;  // offsets_[d] = samples before demos_[d]; back() = size
};

}  // namespace seegrasp::dataset
