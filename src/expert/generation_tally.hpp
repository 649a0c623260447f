#pragma once
// The per-demonstration statistics of a generation run, summed in one place: the one-process
// generator (a tally per worker, added up at the end) and a shard of an MPI run (its demos below
// K) report the same fields the same way. Private to seegrasp::expert.
#include <algorithm>
#include <cstdint>

#include "seegrasp/expert/dataset_generation.hpp"
#include "seegrasp/expert/demo_generator.hpp"

namespace seegrasp::expert::detail {

class GenerationTally {
 public:
  // A demonstration of `samples` (>= 1) samples that goes into the dataset; `r` gives its
  // start, convergence, labels and frames (its images may have been moved out already).
  void keep(const DemoResult& r, std::uint64_t samples) {
    min_samples_ = demos_ == 0 ? samples : std::min(min_samples_, samples);
    max_samples_ = std::max(max_samples_, samples);
    pairs_ += samples;
    ++demos_;
    unconverged_ += r.converged ? 0 : 1;
    attempts_ += static_cast<std::uint64_t>(r.start.attempts);
    clipped_ += static_cast<std::uint64_t>(r.clipped_labels);
    noisy_ += static_cast<std::uint64_t>(r.noisy_frames);
    undetected_ += static_cast<std::uint64_t>(r.undetected_frames);
  }

  // A demonstration made but not needed (beyond the last one the dataset takes).
  void discard() { ++discarded_; }

  void add(const GenerationTally& o) {
    if (o.demos_ > 0) {
      min_samples_ = demos_ == 0 ? o.min_samples_ : std::min(min_samples_, o.min_samples_);
      max_samples_ = std::max(max_samples_, o.max_samples_);
    }
    pairs_ += o.pairs_;
    demos_ += o.demos_;
    discarded_ += o.discarded_;
    unconverged_ += o.unconverged_;
    attempts_ += o.attempts_;
    clipped_ += o.clipped_;
    noisy_ += o.noisy_;
    undetected_ += o.undetected_;
  }

  // Sets the counted fields of `s`: pairs, demos, discarded_demos, unconverged_demos,
  // start_attempts, clipped_labels, noisy_frames, undetected_frames and the samples per demo
  // (0 and 0 without demos). Time, threads and cancelled stay the caller's.
  void write_to(GenerationStats& s) const {
    s.pairs = pairs_;
    s.demos = demos_;
    s.discarded_demos = discarded_;
    s.unconverged_demos = unconverged_;
    s.start_attempts = attempts_;
    s.clipped_labels = clipped_;
    s.noisy_frames = noisy_;
    s.undetected_frames = undetected_;
    s.min_samples_per_demo = min_samples_;
    s.max_samples_per_demo = max_samples_;
  }

 private:
  std::uint64_t pairs_ = 0, demos_ = 0, discarded_ = 0, unconverged_ = 0, attempts_ = 0,
                clipped_ = 0, noisy_ = 0, undetected_ = 0;
  std::uint64_t min_samples_ = 0, max_samples_ = 0;
};

}  // namespace seegrasp::expert::detail
