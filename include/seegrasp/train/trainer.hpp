#pragma once
// The trainer behind `seegrasp train` (docs/training.md): supervised imitation with the paper's
// MSE loss (Eq. 4) on a seegrasp dataset, crash-safe and exactly reproducible.
//
//   train::Trainer trainer(config);          // opens the dataset, builds or loads the network,
//                                            // checks them against each other and the run folder
//   train::TrainingSummary s = trainer.run(); // trains, validates, checkpoints, writes the model
//
// The run folder (config.run_dir):
//   config.json              the effective configuration, the architecture, the dataset's
//                            fingerprint (written when the run starts)
//   log.csv                  step, epoch, lr, train_loss, valid_loss, ..., pairs_per_s, elapsed_s
//   checkpoint.safetensors   weights + optimiser state + position (checkpoint.hpp)
//   model.safetensors        the weights with the lowest validation loss so far
//   last.safetensors         the weights after the last step
// Both model files carry the architecture, the input and the label normalisation (the dataset's
// action_min/action_max) and the run's result fields in their metadata: nn::load_model,
// `seegrasp predict` and control::Controller::load read them as they are.
//
// Reproducibility: the weights after step s depend on the result fields only (trainer_config.hpp)
// - not on the thread count, not on interruptions: a run killed at any moment and resumed with
// config.resume ends with the same bytes in last.safetensors and model.safetensors as a run that
// was never interrupted.
//
// Data parallelism (docs/scaling.md): a step is split into "this rank's share of the global batch's
// gradient" (compute_gradient) and "the optimiser step on the summed gradient" (apply_step).
// DataParallel says which slice of each global batch this process loads and how sums over
// processes are taken; with its defaults (one rank) nothing is summed. The global batch and the
// sample order never depend on the number of ranks (sample_order.hpp).
//
// Threading: a Trainer is used from one thread; it runs its own loader thread and OpenMP teams.
#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>

#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/parameters.hpp"
#include "seegrasp/train/batch_loader.hpp"
#include "seegrasp/train/checkpoint.hpp"
#include "seegrasp/train/sample_order.hpp"
#include "seegrasp/train/trainer_config.hpp"

namespace seegrasp::train {

// A NaN or infinite loss or gradient: the run stopped before that step changed the weights; the
// checkpoint on disk is the last good one.
class DivergedError : public Error {
 public:
  using Error::Error;
};

// Validation on mask/valid: MSE of the normalised outputs (the training loss's definition).
struct ValidationResult {
  double loss = 0.0;                   // mean over samples and the outputs (4, or 5 with yaw)
  std::array<double, 4> mse{};         // per output [vx, vy, vz, width]
  double yaw_mse = -1.0;               // the yaw output's; -1 for a network without one
  // The same MSE over the last quarter of each demonstration's samples (the approach to the
  // goal, where the controller must stop and close the gripper).
  double loss_final = 0.0;
  std::uint64_t samples = 0;
};

struct TrainingSummary {
  std::int64_t steps = 0;        // steps completed in all (this session and before)
  double epochs = 0.0;           // steps / steps_per_epoch
  std::int64_t start_step = 0;   // where this session started (0, or the checkpoint's step)
  double best_valid_loss = std::numeric_limits<double>::quiet_NaN();
  std::int64_t best_step = -1;
  ValidationResult final_validation;  // the validation after the last step
  double final_train_loss = std::numeric_limits<double>::quiet_NaN();  // last logged mean
  // Training pairs per second of this session's step time (loader waits included, validation
  // and checkpoint writing excluded) and over its whole wall time.
  double train_pairs_per_s = 0.0;
  double overall_pairs_per_s = 0.0;
  // Median wall time of one step in this session (the steady state: the first step, which sizes
  // the workspace, and occasional stalls do not count), s; and full batches / that.
  double step_s_median = 0.0;
  double steady_pairs_per_s = 0.0;
  double wall_s = 0.0;           // this session
  double loader_wait_s = 0.0;    // time steps waited for the loader (this session)
  double checkpoint_s = 0.0;     // time spent writing checkpoints and models
  double validation_s = 0.0;     // time spent validating
  bool stopped_early = false;    // stop_after_steps hit or cancelled: no final files written
  bool cancelled = false;        // TrainerHooks::cancel stopped the run (stopped_early too)
  // Memory: the network's weights (each of weights, gradients and Adam's two moments is this
  // big) and the training session's workspace (activations of a batch and scratch), bytes.
  std::size_t weight_bytes = 0;
  std::size_t workspace_bytes = 0;
};

// How a data-parallel driver plugs in (docs/scaling.md). One process: the defaults. Construct the
// Trainer on every rank before any rank calls run() (a barrier): the constructor inspects the
// run folder that rank 0's run() then writes into. Every rank reads the dataset and, on resume,
// the checkpoint; rank 0 alone writes files.
struct DataParallel {
  int rank = 0;
  int ranks = 1;
  // Sums the gradients over all ranks in place (every tensor, in order). Empty: one rank.
  std::function<void(nn::Gradients&)> sum_gradients;
  // Sums small vectors of doubles over all ranks in place (losses, counts). Empty: one rank.
  std::function<void(std::span<double>)> sum_values;
};

struct TrainerHooks {
  // Progress bar (terminal) or plain lines (otherwise) with loss, pairs/s and ETA. nullptr: none.
  std::FILE* progress = stderr;
  // Notes for the user ("no checkpoint in RUN yet: starting from the beginning"). Empty: a line
  // on `progress`.
  std::function<void(const std::string&)> message;
  // Called with every training batch before its step (tests check the order with it).
  std::function<void(const LoadedBatch&)> on_batch;
  // When it becomes true (set from a signal handler, say), run() stops before its next step as a
  // kill would: the checkpoint on disk stays the last one written, nothing else is written, and
  // the summary says cancelled. One process only (a data-parallel run's ranks must stop in step).
  const std::atomic<bool>* cancel = nullptr;
  DataParallel parallel;
};

class Trainer {
 public:
  // Validates the config, opens the dataset, builds the network (preset, or init file) with the
  // dataset's input size and pixel format, and inspects the run folder. Nothing is written yet.
  // Throws ConfigError: bad config, a dataset the network cannot take (non-square images, a side
  // outside [63, 1024], an init file with another pixel format), an empty split, a run folder
  // that already holds a run without config.resume, or one whose config.json differs in a result
  // field (the message lists them) or whose dataset/init file has other contents. FileError,
  // FormatError naming the file for unreadable or malformed dataset, init, config.json or
  // checkpoint.
  explicit Trainer(TrainerConfig config, TrainerHooks hooks = {});
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  // Trains up to the stop criterion, validating and checkpointing as configured, and writes
  // model.safetensors and last.safetensors. Returns early (stopped_early) at stop_after_steps.
  // Throws DivergedError (NaN/Inf loss or gradient: the last good checkpoint stays), FormatError
  // naming the demo and sample for a corrupt dataset chunk, FileError for write failures.
  TrainingSummary run();

  const TrainerConfig& config() const;
  const nn::Model& model() const;  // the weights being trained, with their normalisations
  const SampleOrder& order() const;
  std::int64_t total_steps() const;
  std::int64_t step() const;       // steps completed
  const TrainerState& state() const;

  // ---- one step, in two halves (the data-parallel seam) --------------------------------------
  // This rank's share of the global batch's gradient: overwrites `gradients` with
  // (n / N) * d(mean loss over the n pairs of `batch`)/dw, where N = batch.global_size, and
  // returns (n / N) * that mean loss, so summing over a partition of the global batch gives the
  // global batch's gradient and loss (exactly, for one rank: no scaling when n = N). Dropout
  // masks are drawn from (seed, batch.step, batch.first). Does not change the weights.
  // Throws ConfigError if the batch does not fit the network or the gradients' layout is wrong.
  double compute_gradient(const LoadedBatch& batch, nn::Gradients& gradients);
  // Applies the optimiser to the summed gradient of step step(): sets the learning rate of the
  // step's epoch, checks that `loss` and every gradient are finite (else DivergedError, weights
  // unchanged), steps, and advances step(). Throws ConfigError for a wrong layout.
  void apply_step(const nn::Gradients& gradients, double loss);
  // Validates the current weights on mask/valid (this rank's slice, summed over ranks).
  ValidationResult validate_now();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::train
