#pragma once
// What a training run does: the dataset, the run folder, the network's starting point, the
// optimiser and its schedule, the batch order and the reliability settings (docs/training.md).
//
//   TrainerConfig config = TrainerConfig::for_preset("quick");  // the preset's recipe
//   config.dataset = "D.h5";
//   config.run_dir = "runs/quick";
//   config.validate();
//
// Fields split in two kinds:
//   - result fields decide the trained weights (dataset content, preset/init, optimiser, rates,
//     batch, dropout, shuffle, seed, and validate_every_steps, which decides the candidates for
//     model.safetensors). A run folder remembers them in config.json, and --resume refuses a
//     configuration that differs in any of them.
//   - control fields only decide how the run is carried out (threads, checkpoint and log
//     intervals, the stop criterion epochs/steps, resume). They may change between a run and
//     its resumption without changing the result: the weights after step s are the same
//     whatever they are (the network is deterministic whatever the thread count, and every
//     random stream is a function of the seed and the step or epoch).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/nn/training_precision.hpp"

namespace seegrasp::train {

enum class OptimizerKind { Adam, Sgd };

std::string_view optimizer_name(OptimizerKind kind);  // "adam" | "sgd"
// Throws ConfigError naming `where` for anything but "adam" or "sgd".
OptimizerKind parse_optimizer(std::string_view name, std::string_view where);

struct TrainerConfig {
  // ---- result fields ------------------------------------------------------------------------
  std::filesystem::path dataset;  // seegrasp dataset (HDF5, docs/dataset.md); required
  // Architecture preset ("quick" or "paper") used when `init` is empty. The input size and pixel
  // format always follow the dataset's images.
  std::string preset = "paper";
  // Optional starting weights (a seegrasp or PyTorch-written safetensors file with our tensor
  // names, e.g. converted ImageNet AlexNet). The architecture then comes from the file, except
  // the input size, which follows the dataset; its pixel format must match the dataset's.
  std::filesystem::path init;
  OptimizerKind optimizer = OptimizerKind::Adam;
  double learning_rate = 1e-4;  // initial rate (Adam: torch.optim.Adam's lr)
  int lr_step_epochs = 10;      // the rate is multiplied by lr_gamma every lr_step_epochs epochs
  double lr_gamma = 0.5;        // (0, 1]; 1 = constant rate
  int batch_size = 256;         // pairs per optimiser step (the global batch)
  // Dropout after each hidden layer's ReLU; < 0 keeps the architecture's (preset: 0, or the
  // init file's value).
  double dropout = -1.0;
  // true: each epoch visits the training samples in a permutation drawn from (seed, epoch);
  // false: in file order (demos in mask/train order, samples in order), as --no-shuffle.
  bool shuffle = true;
  // Seeds the initial weights (without init), the epoch permutations and the dropout masks.
  std::uint64_t seed = 0;
  // What the training steps multiply in (nn/training_precision.hpp): bf16 mixed precision where
  // the CPU has AVX-512 BF16 (the default there: the fastest), fp32 everywhere. Validation and
  // the saved model stay float32 either way.
  nn::TrainingPrecision precision = nn::fastest_training_precision();

  // ---- control fields -----------------------------------------------------------------------
  std::filesystem::path run_dir;  // the run folder (created if missing); required
  // Stop criterion: `steps` optimiser steps if > 0, else `epochs` full passes over mask/train.
  int epochs = 30;
  std::int64_t steps = 0;
  int threads = 0;  // compute threads; 0 = all cores (OMP_NUM_THREADS if set)
  // A checkpoint is written after every epoch, after every validation and every
  // checkpoint_every_steps steps (0: only those). A kill loses at most the steps since.
  std::int64_t checkpoint_every_steps = 500;
  // Validation on mask/valid after every epoch, at the end, and every validate_every_steps
  // steps if > 0. (A result field: it decides which weights become model.safetensors.)
  std::int64_t validate_every_steps = 0;
  // A row of log.csv every log_every_steps steps (plus one per validation), >= 1.
  std::int64_t log_every_steps = 50;
  // Batches the loader thread prepares ahead of the step that uses them, >= 1.
  int prefetch_batches = 2;
  // Continue the run in run_dir from its checkpoint (or start it when it has none yet).
  bool resume = false;
  // For tests of interrupted runs: after this many steps in total, stop as a kill would (no
  // checkpoint, no final files). 0 = never.
  std::int64_t stop_after_steps = 0;

  // The preset's training recipe (rates, batch, epochs, schedule) with `preset` set:
  //   paper: Adam, lr 1e-4, batch 256, halved every 10 epochs, 30 epochs (paper §4.4).
  //   quick: the recipe tuned for the quick dataset on 2 cores (docs/training.md).
  // Throws ConfigError naming the allowed presets.
  static TrainerConfig for_preset(std::string_view preset);

  // Throws ConfigError naming the field ("trainer.batch_size = 0: expected ...").
  void validate() const;
};

// The effective configuration as JSON text (all fields), for RUN/config.json.
std::string config_to_json(const TrainerConfig& config);
// Parses config_to_json()'s text. `source` names the file in messages. Throws FormatError.
TrainerConfig config_from_json(std::string_view json, std::string_view source);

// The result fields as canonical JSON (no paths of the run folder, no control fields): what the
// trained model's metadata records and what resume compares.
std::string result_fields_json(const TrainerConfig& config);

// The result fields that differ between `saved` and `now`, one "field: saved X, now Y" each.
// The dataset and init files are not compared here (a moved file is the same file): the trainer
// compares their contents' fingerprints.
std::vector<std::string> result_differences(const TrainerConfig& saved, const TrainerConfig& now);

}  // namespace seegrasp::train
