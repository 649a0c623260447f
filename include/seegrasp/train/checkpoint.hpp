#pragma once
// The trainer's checkpoint: one safetensors file (RUN/checkpoint.safetensors) holding everything
// a run needs to continue bit-identically, written atomically (temp + fsync + rename), so a kill
// at any moment leaves either the previous checkpoint or the new one:
//   tensors   the weights under the model's names (features.*, head.*), and with Adam its moments
//             (exp_avg.<name>, exp_avg_sq.<name>)
//   metadata  "seegrasp_checkpoint" = "1", the trainer's position (TrainerState, keys
//             "trainer.*"), the optimiser's metadata (Adam: "optimizer", "step", "learning_rate",
//             ...; SGD: "optimizer" = "sgd"), and the run's result-fields hash.
// The random streams (epoch permutations, dropout masks) are functions of (seed, epoch, step),
// so the step count *is* the RNG and data position: nothing else needs saving.
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <string>

#include "seegrasp/nn/optimizer.hpp"
#include "seegrasp/nn/parameters.hpp"

namespace seegrasp::train {

struct TrainerState {
  std::int64_t step = 0;  // optimiser steps completed (the next step's index)
  // The best validation loss so far (MSE on mask/valid) and the step it was measured after.
  double best_valid_loss = std::numeric_limits<double>::infinity();
  std::int64_t best_step = -1;
  std::int64_t last_valid_step = -1;  // step of the latest validation, -1 = none yet
  double last_valid_loss = std::numeric_limits<double>::quiet_NaN();
  // Training-loss accumulator of the log row in progress (so log.csv resumes exactly too).
  double log_loss_sum = 0.0;
  std::int64_t log_loss_count = 0;
  double elapsed_s = 0.0;  // wall time spent on the steps so far, s (informative)
  // Hash of the run's result fields (trainer_config.hpp) and dataset fingerprint: a checkpoint
  // from another run is refused.
  std::string run_hash;
};

// Writes the checkpoint atomically. `adam` is null for SGD. Throws FileError naming the path,
// ConfigError if the tensors cannot be serialised.
void write_checkpoint(const std::filesystem::path& path, const nn::Parameters& weights,
                      const nn::Adam* adam, const TrainerState& state);

// Reads a checkpoint into `weights` (which must already have the run's layout) and `adam`
// (null for SGD) and returns the state. Throws FileError, FormatError naming the file and the
// tensor or key (missing, wrong shape, non-finite weights, the wrong optimiser); after a throw
// `weights` may be partly overwritten.
TrainerState read_checkpoint(const std::filesystem::path& path, nn::Parameters& weights,
                             nn::Adam* adam);

// What a checkpoint says about itself, read from its header and metadata alone (no tensor data),
// for `seegrasp inspect`.
struct CheckpointSummary {
  TrainerState state;
  std::string optimizer;              // "adam" or "sgd"
  double learning_rate = 0.0;         // Adam's current rate (NaN for SGD: not recorded)
  std::size_t weight_tensors = 0;     // the model's (features.*, head.*)
  std::size_t optimizer_tensors = 0;  // Adam's moments
  std::uint64_t parameters = 0;       // elements of the weight tensors
};

// Whether `metadata` (a safetensors file's) marks a trainer checkpoint.
bool is_checkpoint_metadata(const std::map<std::string, std::string>& metadata);

// Throws FileError, FormatError naming the file and the key (not a checkpoint, a malformed value).
CheckpointSummary read_checkpoint_summary(const std::filesystem::path& path);

}  // namespace seegrasp::train
