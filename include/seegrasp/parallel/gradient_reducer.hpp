#pragma once
// Sums a network's gradients over the ranks of a Communicator with MPI_Allreduce, in buckets
// (docs/scaling.md):
//   - consecutive small tensors (biases, the convolutions) are packed into one buffer of up to
//     `bucket_bytes` and reduced in one call, so a step pays MPI's latency a few times, not once
//     per tensor (the paper network has 22 tensors, 19 of them under 4 MB);
//   - a tensor larger than a bucket is reduced in place in bucket-sized pieces, so no copy of the
//     387 MB head is ever made and each call stays well under MPI's int count.
// The reduction is blocking and starts after the backward pass; docs/scaling.md says why it is
// not overlapped with it.
//
// The ranks must get the same bits, or their weights drift apart. MPI recommends but does not
// promise it; Open MPI's algorithms give it here, and `seegrasp train` compares a hash of every
// rank's final weights (src/cli/train.cpp) so a library that does not is caught.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "seegrasp/nn/parameters.hpp"
#include "seegrasp/parallel/communicator.hpp"

namespace seegrasp::parallel {

struct GradientReducerConfig {
  std::size_t bucket_bytes = 16000000;  // >= 4 (one float); the CLI's --bucket-mb 16
  // For measuring: a barrier before each sum, so that `seconds` is the reduction itself and
  // `wait_seconds` the time this rank waited for the slowest one. Off in normal runs (it costs
  // one more latency a step).
  bool barrier_first = false;
  // Throws ConfigError naming the field.
  void validate() const;
};

struct ReductionStats {
  std::uint64_t calls = 0;       // sum() calls (steps)
  std::uint64_t allreduces = 0;  // MPI_Allreduce calls over all steps
  std::uint64_t bytes = 0;       // bytes reduced per rank over all steps
  double seconds = 0.0;          // wall time inside sum(), packing included (and the wait for
                                 // the slowest rank, unless barrier_first)
  double wait_seconds = 0.0;     // in the barrier (barrier_first only)
};

class GradientReducer {
 public:
  explicit GradientReducer(Communicator& world, GradientReducerConfig config = {});

  // Sums every tensor of `gradients` over the ranks in place. Collective: every rank calls it
  // with the same layout. Allocates its packing buffer on the first call only.
  void sum(nn::Gradients& gradients);

  const ReductionStats& stats() const { return stats_; }

 private:
  Communicator& world_;
  GradientReducerConfig config_;
  std::vector<float> pack_;
  ReductionStats stats_;
};

}  // namespace seegrasp::parallel
