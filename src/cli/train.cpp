// `seegrasp train`: the trainer (include/seegrasp/train/trainer.hpp, docs/training.md).
#include <sys/resource.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "command.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/train/trainer.hpp"

namespace seegrasp::cli {
namespace {

// Options left unset take the preset's recipe (TrainerConfig::for_preset).
struct TrainOptions {
  std::filesystem::path dataset, out, init, json;
  std::string preset = "paper";
  std::optional<std::string> optimizer;
  std::optional<double> lr, lr_gamma, dropout;
  std::optional<int> lr_step, batch, epochs;
  std::optional<std::int64_t> steps, checkpoint_every, validate_every, log_every;
  bool no_shuffle = false;
  std::uint64_t seed = 0;
  int threads = 0;
  bool resume = false;
  std::int64_t stop_after_steps = 0;
};

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;  // KiB on Linux
}

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

void run_train(const TrainOptions& o) {
  train::TrainerConfig c = train::TrainerConfig::for_preset(o.preset);
  c.dataset = o.dataset;
  c.run_dir = o.out;
  c.init = o.init;
  if (o.optimizer) c.optimizer = train::parse_optimizer(*o.optimizer, "--optimizer");
  if (o.lr) c.learning_rate = *o.lr;
  if (o.lr_step) c.lr_step_epochs = *o.lr_step;
  if (o.lr_gamma) c.lr_gamma = *o.lr_gamma;
  if (o.batch) c.batch_size = *o.batch;
  if (o.epochs) c.epochs = *o.epochs;
  if (o.steps) c.steps = *o.steps;
  if (o.dropout) c.dropout = *o.dropout;
  if (o.checkpoint_every) c.checkpoint_every_steps = *o.checkpoint_every;
  if (o.validate_every) c.validate_every_steps = *o.validate_every;
  if (o.log_every) c.log_every_steps = *o.log_every;
  c.shuffle = !o.no_shuffle;
  c.seed = o.seed;
  c.threads = o.threads;
  c.resume = o.resume;
  c.stop_after_steps = o.stop_after_steps;

  train::Trainer trainer(c);
  const auto& a = trainer.model().architecture;
  std::cerr << "train: " << a.input_size << "x" << a.input_size << " "
            << nn::pixel_format_name(a.pixel_format) << ", width x" << a.width_multiplier << ", "
            << a.parameter_count() << " parameters; " << trainer.order().samples()
            << " training pairs, " << trainer.order().steps_per_epoch() << " steps of "
            << c.batch_size << " an epoch, " << trainer.total_steps() << " steps\n";
  const train::TrainingSummary s = trainer.run();

  nlohmann::ordered_json out;
  out["run"] = c.run_dir.string();
  out["model"] = (c.run_dir / "model.safetensors").string();
  out["last"] = (c.run_dir / "last.safetensors").string();
  out["steps"] = s.steps;
  out["epochs"] = s.epochs;
  out["start_step"] = s.start_step;
  out["stopped_early"] = s.stopped_early;
  out["best_valid_loss"] = finite_or_null(s.best_valid_loss);
  out["best_step"] = s.best_step;
  out["final_valid_loss"] = finite_or_null(s.final_validation.loss);
  out["final_valid_loss_final_quarter"] = finite_or_null(s.final_validation.loss_final);
  out["final_train_loss"] = finite_or_null(s.final_train_loss);
  out["train_pairs_per_s"] = s.train_pairs_per_s;
  out["overall_pairs_per_s"] = s.overall_pairs_per_s;
  out["step_s_median"] = s.step_s_median;
  out["steady_pairs_per_s"] = s.steady_pairs_per_s;
  out["wall_s"] = s.wall_s;
  out["loader_wait_s"] = s.loader_wait_s;
  out["validation_s"] = s.validation_s;
  out["checkpoint_s"] = s.checkpoint_s;
  out["weights_mb"] = double(s.weight_bytes) / (1 << 20);
  out["workspace_mb"] = double(s.workspace_bytes) / (1 << 20);
  out["peak_rss_mb"] = peak_rss_mb();
  const std::string text = out.dump(2) + "\n";
  if (!o.json.empty()) write_file_atomically(o.json, text);
  if (s.stopped_early) {
    std::cerr << "train: stopped after step " << s.steps << " (--stop-after-steps), as a kill "
              << "would: resume with --resume\n";
  } else {
    std::cerr << "train: best validation MSE " << s.best_valid_loss << " after step "
              << s.best_step << " -> " << out["model"].get<std::string>() << "\n";
  }
}

void add_train(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  auto* cmd = app.add_subcommand(
      "train",
      "Train the policy network on a dataset (supervised imitation, MSE loss). Writes "
      "RUN/config.json, RUN/log.csv, RUN/checkpoint.safetensors, RUN/model.safetensors (best on "
      "mask/valid) and RUN/last.safetensors. Killed runs continue with --resume and end "
      "bit-identical to an uninterrupted run. Options left out take the preset's recipe.");
  cmd->add_option("--dataset", o->dataset, "Dataset file (HDF5, from seegrasp generate)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Run folder (created if missing)")->required();
  cmd->add_option("--preset", o->preset,
                  "Network and recipe: quick (width x0.25, small head; lr 1e-3, batch 64, 8 "
                  "epochs, halved every 3) or paper (AlexNet, the paper's head; Adam lr 1e-4, "
                  "batch 256, 30 epochs, halved every 10). Input size and channels always follow "
                  "the dataset")
      ->default_val("paper")
      ->check(CLI::IsMember({"paper", "quick"}));
  cmd->add_option("--init", o->init,
                  "Start from these weights (safetensors with our tensor names, e.g. ImageNet "
                  "AlexNet from tools/convert_torchvision_alexnet.py); the architecture comes "
                  "from the file, the input size from the dataset. Default: random (PyTorch's "
                  "initialisation, from --seed)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--optimizer", o->optimizer, "adam or sgd (plain, no momentum) [adam]")
      ->check(CLI::IsMember({"adam", "sgd"}));
  cmd->add_option("--lr", o->lr, "Initial learning rate [preset: 1e-4 paper, 1e-3 quick]");
  cmd->add_option("--lr-step", o->lr_step,
                  "Multiply the rate by --lr-gamma every this many epochs (stepped per epoch) "
                  "[preset: 10 paper, 3 quick]");
  cmd->add_option("--lr-gamma", o->lr_gamma, "Factor of each rate step, in (0, 1] [0.5]");
  cmd->add_option("--batch", o->batch, "Pairs per optimiser step [preset: 256 paper, 64 quick]");
  auto* epochs = cmd->add_option("--epochs", o->epochs,
                                 "Passes over mask/train [preset: 30 paper, 8 quick]");
  cmd->add_option("--steps", o->steps, "Optimiser steps in all (instead of --epochs)")
      ->excludes(epochs);
  cmd->add_option("--dropout", o->dropout,
                  "Dropout after each hidden layer's ReLU, in [0, 1) [the network's: 0]");
  cmd->add_flag("--no-shuffle", o->no_shuffle,
                "Batches in file order (mask/train's demos, samples in order) instead of a "
                "seeded permutation per epoch");
  cmd->add_option("--seed", o->seed, "Seeds the initial weights, the order and dropout")
      ->default_val(0);
  cmd->add_option("--threads", o->threads,
                  "Compute threads; 0 = all cores. The result does not depend on it")
      ->default_val(0)
      ->check(CLI::Range(0, 256));
  cmd->add_flag("--resume", o->resume,
                "Continue the run in --out from its checkpoint (or start it if it has none); "
                "the configuration must be the one it was started with");
  cmd->add_option("--checkpoint-every", o->checkpoint_every,
                  "Also checkpoint every this many steps; 0 = only after each epoch and "
                  "validation [preset: 500 paper, 200 quick]");
  cmd->add_option("--validate-every", o->validate_every,
                  "Also validate every this many steps; 0 = after each epoch and at the end [0]");
  cmd->add_option("--log-every", o->log_every,
                  "A row of log.csv every this many steps [preset: 50 paper, 25 quick]");
  cmd->add_option("--json", o->json, "Also write a JSON summary (losses, pairs/s, peak RSS)");
  // For the resume tests: stop after this many steps as a kill would (no checkpoint, no model).
  cmd->add_option("--stop-after-steps", o->stop_after_steps)->group("");
  cmd->callback([o] { run_train(*o); });
}

}  // namespace
}  // namespace seegrasp::cli

SEEGRASP_COMMAND(seegrasp::cli::add_train)
