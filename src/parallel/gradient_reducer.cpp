#include "seegrasp/parallel/gradient_reducer.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::parallel {

void GradientReducerConfig::validate() const {
  if (bucket_bytes < sizeof(float)) {
    check::fail("GradientReducerConfig", "bucket_bytes", bucket_bytes, "at least 4 (one float)");
  }
}

GradientReducer::GradientReducer(Communicator& world, GradientReducerConfig config)
    : world_(world), config_(config) {
  config_.validate();
}

void GradientReducer::sum(nn::Gradients& gradients) {
  using Clock = std::chrono::steady_clock;
  if (config_.barrier_first) {
    const auto tb = Clock::now();
    world_.barrier();
    stats_.wait_seconds += std::chrono::duration<double>(Clock::now() - tb).count();
  }
  const auto t0 = Clock::now();
  const std::size_t bucket = config_.bucket_bytes / sizeof(float);
  auto tensors = gradients.tensors();
  std::size_t i = 0;
  while (i < tensors.size()) {
    std::span<float> t = tensors[i].span();
    if (t.size() >= bucket) {
      // A large tensor: in place, in bucket-sized pieces (no copy).
      for (std::size_t at = 0; at < t.size(); at += bucket) {
        world_.sum(t.subspan(at, std::min(bucket, t.size() - at)));
        ++stats_.allreduces;
      }
      ++i;
      continue;
    }
    // A run of small tensors: packed into one buffer, reduced once, unpacked.
    std::size_t end = i, used = 0;
    while (end < tensors.size() && tensors[end].span().size() < bucket &&
           used + tensors[end].span().size() <= bucket) {
      used += tensors[end].span().size();
      ++end;
    }
    if (pack_.size() < bucket) pack_.resize(bucket);
    std::size_t at = 0;
    for (std::size_t k = i; k < end; ++k) {
      const auto s = tensors[k].span();
      std::memcpy(pack_.data() + at, s.data(), s.size() * sizeof(float));
      at += s.size();
    }
    world_.sum(std::span<float>(pack_.data(), used));
    ++stats_.allreduces;
    at = 0;
    for (std::size_t k = i; k < end; ++k) {
      auto s = tensors[k].span();
      std::memcpy(s.data(), pack_.data() + at, s.size() * sizeof(float));
      at += s.size();
    }
    i = end;
  }
  ++stats_.calls;
  stats_.bytes += std::uint64_t(gradients.element_count()) * sizeof(float);
  stats_.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace seegrasp::parallel
