#include "seegrasp/dataset/sample_index.hpp"

#include <algorithm>

#include "seegrasp/core/error.hpp"

namespace seegrasp::dataset {

SampleIndex::SampleIndex(const Reader& reader, std::string_view split)
    : SampleIndex(reader, reader.split(split)) {}

SampleIndex::SampleIndex(const Reader& reader, std::vector<std::uint32_t> demos)
    : demos_(std::move(demos)) {
  offsets_.reserve(demos_.size() + 1);
  offsets_.push_back(0);
  for (const std::uint32_t d : demos_)
    offsets_.push_back(offsets_.back() + reader.demo(d).num_samples);
}

SampleRef SampleIndex::operator[](std::uint64_t k) const {
  if (k >= size()) {
    throw ConfigError("SampleIndex: position " + std::to_string(k) + " is past the end (" +
                      std::to_string(size()) + " samples)");
  }
  // The last demo whose first sample is at or before k.
  const auto it = std::upper_bound(offsets_.begin(), offsets_.end(), k) - 1;
  const auto d = static_cast<std::size_t>(it - offsets_.begin());
  return SampleRef{demos_[d], static_cast<std::uint32_t>(k - *it)};
}

void SampleIndex::range(std::uint64_t first, std::size_t count, std::vector<SampleRef>& out) const {
  if (first > size() || count > size() - first) {
    throw ConfigError("SampleIndex: range [" + std::to_string(first) + ", " +
                      std::to_string(first + count) + ") is past the end (" +
                      std::to_string(size()) + " samples)");
  }
  out.resize(count);
  if (count == 0) return;
  SampleRef ref = (*this)[first];
  auto d = static_cast<std::size_t>(std::upper_bound(offsets_.begin(), offsets_.end(), first) -
                                    offsets_.begin() - 1);
  for (std::size_t i = 0; i < count; ++i) {
    out[i] = ref;
    // Step to the next sample, moving on to the next demo at the end of this one.
    if (offsets_[d] + ref.index + 1 < offsets_[d + 1]) {
      ++ref.index;
    } else if (d + 1 < demos_.size()) {
      ++d;
      // Skip demos with no samples (not produced by our writer, but cheap to allow).
      while (d + 1 < demos_.size() && offsets_[d] == offsets_[d + 1]) ++d;
      ref = SampleRef{demos_[d], 0};
    }
  }
}

std::vector<SampleRef> SampleIndex::all() const {
  std::vector<SampleRef> out;
  range(0, static_cast<std::size_t>(size()), out);
  return out;
}

}  // namespace seegrasp::dataset
