#pragma once
// Dataset generation split over processes (docs/scaling.md): `mpirun -np R seegrasp
// generate` runs this on every rank. The result is the file one process would have written,
// byte for byte: demos 0..K-1, K the smallest count whose samples reach `pairs`, each demo made
// from (seed, its index) only.
//
//   1. generate_shard() on every rank: rank r makes demos r, r+R, r+2R, ... (its worker threads
//      take them in order) into its own shard file, shard_path(out, r, R), where local demo j is
//      demo r + j*R of the dataset. The calling thread meets the other ranks every
//      `progress_interval_s` through ShardExchange::allgather with the sample counts of its
//      finished demos; once every demo below some K is known and they reach `pairs`, every rank
//      knows the same K and stops taking new demos (those it is making are finished and stored,
//      so each shard holds demos 0..J-1 without gaps; the ones >= K are not used).
//   2. merge_shards() on rank 0 once every shard is complete: reads demos 0..K-1 from the
//      shards in order and writes them through dataset::Writer with the configuration the
//      one-process generator uses (temp + rename), so the bytes are the same.
//   3. The caller removes the shards (remove_shards).
//
// Cancel and failure are agreed through the same exchange, so every rank leaves the loop after
// the same meeting: nobody waits in a collective for a rank that left. A shard's writer removes
// its temporary when it is not finished; nothing appears under `out` unless the merge finished.
//
// MPI-free: the caller supplies the collective (seegrasp::parallel's Communicator::allgather in
// the CLI; threads with a shared-memory stand-in in the tests).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

#include "seegrasp/expert/dataset_generation.hpp"
#include "seegrasp/expert/generator_config.hpp"

namespace seegrasp::expert {

struct ShardExchange {
  int rank = 0;
  int ranks = 1;
  // Collective: every rank calls it the same number of times, from the thread that called
  // generate_shard; returns every rank's `mine` by rank. Required.
  std::function<std::vector<std::vector<std::uint64_t>>(const std::vector<std::uint64_t>&)>
      allgather;
  // Throws ConfigError naming the field.
  void validate() const;
};

struct ShardResult {
  std::filesystem::path path;       // the shard file (none if local_demos == 0)
  std::uint64_t demos_needed = 0;   // K, the same on every rank (0 if cancelled)
  std::uint64_t local_demos = 0;    // demos in the shard, some possibly >= K
  // This rank's share of the dataset's statistics: only its demos below K count (pairs, demos,
  // start_attempts, ...; discarded_demos are its demos >= K). seconds: this rank's wall time.
  GenerationStats stats;
};

// "<out>.shard-<rank>-of-<ranks>": beside the output, so a shared file system holds both.
std::filesystem::path shard_path(const std::filesystem::path& out, int rank, int ranks);

// Step 1 on this rank. `options.pairs`, `seed`, `threads` (this rank's workers), `cancel` and
// `on_progress` (the demos known to all ranks so far) as for generate_dataset. Throws as
// generate_dataset; Error("another rank failed ...") when the exchange reports a failure
// elsewhere. On cancel: stats.cancelled, no shard left.
ShardResult generate_shard(const std::filesystem::path& out, const GeneratorConfig& config,
                           const GenerationOptions& options, const ShardExchange& exchange);

// Step 2: writes `out` from shards[r] (r = 0..ranks-1, each complete) holding demos r + j*ranks,
// demos 0..demos_needed-1. Throws FormatError if a shard lacks a demo it should hold or its
// images differ in format, FileError if `out` cannot be written (nothing left under it).
// Returns pairs, demos and seconds (of the merge).
GenerationStats merge_shards(const std::filesystem::path& out, const GeneratorConfig& config,
                             const GenerationOptions& options,
                             const std::vector<std::filesystem::path>& shards,
                             std::uint64_t demos_needed);

// Removes the shard files of `out` for `ranks` ranks (missing ones are fine).
void remove_shards(const std::filesystem::path& out, int ranks);

}  // namespace seegrasp::expert
