// `seegrasp train`: the trainer (include/seegrasp/train/trainer.hpp, docs/training.md).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "command.hpp"
#include "vocabulary.hpp"
#include "whole_number.hpp"
#include "mpi_launch.hpp"
#include "stop_request.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/resource_usage.hpp"
#include "seegrasp/train/trainer.hpp"
#if defined(SEEGRASP_HAVE_PARALLEL)
#include "seegrasp/parallel/communicator.hpp"
#include "seegrasp/parallel/gradient_reducer.hpp"
#endif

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
  std::uint64_t seed = train::TrainerConfig{}.seed;
  std::optional<std::string> precision;
  int threads = train::TrainerConfig{}.threads;
  bool resume = false;
  std::int64_t stop_after_steps = 0;
  double bucket_mb = 16.0;  // MPI: gradient allreduce bucket
  bool allreduce_timing = false;  // MPI: a barrier before each allreduce (measuring)
};

// What a data-parallel run adds to the summary (rank 0's view).
struct ParallelReport {
  int ranks = 1;
  int threads_per_rank = 0;
  double allreduce_s = 0.0;  // inside the gradient sums, this session
  double allreduce_wait_s = -1.0;  // waiting for the slowest rank (measured with a barrier), or -1
  std::uint64_t allreduce_steps = 0, allreduce_calls = 0, allreduce_bytes = 0;
};

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

train::TrainerConfig make_config(const TrainOptions& o) {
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
  if (o.precision) c.precision = nn::parse_training_precision(*o.precision, "--precision");
  c.threads = o.threads;
  c.resume = o.resume;
  c.stop_after_steps = o.stop_after_steps;
  return c;
}

void describe(const train::Trainer& trainer, const train::TrainerConfig& c) {
  const auto& a = trainer.model().architecture;
  std::cerr << "train: " << a.input_size << "x" << a.input_size << " "
            << nn::pixel_format_name(a.pixel_format) << ", width x" << a.width_multiplier << ", "
            << a.parameter_count() << " parameters; " << trainer.order().samples()
            << " training pairs, " << trainer.order().steps_per_epoch() << " steps of "
            << c.batch_size << " an epoch, " << trainer.total_steps() << " steps, "
            << nn::training_precision_name(c.precision) << " products\n";
}

void report(const TrainOptions& o, const train::TrainerConfig& c, const train::TrainingSummary& s,
            const ParallelReport& p) {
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
  out["precision"] = std::string(nn::training_precision_name(c.precision));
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
  out["peak_rss_mb"] = peak_rss_mib();  // this process (rank 0)
  out["ranks"] = p.ranks;
  if (p.ranks > 1) {
    const double steps = double(std::max<std::uint64_t>(1, p.allreduce_steps));
    out["threads_per_rank"] = p.threads_per_rank;
    out["allreduce_s"] = p.allreduce_s;
    out["allreduce_ms_per_step"] = 1e3 * p.allreduce_s / steps;
    out["allreduce_calls_per_step"] = double(p.allreduce_calls) / steps;
    out["allreduce_mb_per_step"] = double(p.allreduce_bytes) / steps / 1e6;
    if (p.allreduce_wait_s >= 0) out["allreduce_wait_ms_per_step"] = 1e3 * p.allreduce_wait_s / steps;
  }
  const std::string text = out.dump(2) + "\n";
  if (!o.json.empty()) write_json_output(o.json, text);
  if (s.stopped_early) {
    std::cerr << "train: stopped after step " << s.steps << " (--stop-after-steps), as a kill "
              << "would: resume with --resume\n";
  } else {
    std::cerr << "train: best validation MSE " << s.best_valid_loss << " after step "
              << s.best_step << " -> " << out["model"].get<std::string>() << "\n";
  }
  if (p.ranks > 1) {
    const double steps = double(std::max<std::uint64_t>(1, p.allreduce_steps));
    std::cerr << "train: " << p.ranks << " ranks x " << p.threads_per_rank
              << " threads; gradient allreduce " << 1e3 * p.allreduce_s / steps << " ms/step ("
              << double(p.allreduce_bytes) / steps / 1e6 << " MB, "
              << double(p.allreduce_calls) / steps << " calls)\n";
  }
}

#if defined(SEEGRASP_HAVE_PARALLEL)
// FNV-1a over the weights' bytes: the ranks compare their final weights with it.
std::uint64_t weights_hash(const nn::Parameters& weights) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const auto& t : weights.tensors()) {
    const auto* b = reinterpret_cast<const unsigned char*>(t.data());
    for (std::size_t i = 0; i < t.size() * sizeof(float); ++i) h = (h ^ b[i]) * 1099511628211ULL;
  }
  return h;
}

// `mpirun -np N seegrasp train`: every rank runs a Trainer on its slice of each global batch;
// the gradients and losses are summed here, so every rank takes the same optimiser step.
void run_train_mpi(const TrainOptions& o) {
  parallel::Communicator world;
  const int rank = world.rank(), ranks = world.ranks();
  train::TrainerConfig c = make_config(o);
  c.threads = threads_per_rank(o.threads, world.local_ranks());
  parallel::GradientReducer reducer(
      world, {.bucket_bytes = std::max<std::size_t>(4, std::size_t(o.bucket_mb * 1e6)),
              .barrier_first = o.allreduce_timing});

  train::TrainerHooks hooks;
  hooks.parallel.rank = rank;
  hooks.parallel.ranks = ranks;
  hooks.parallel.sum_gradients = [&](nn::Gradients& g) { reducer.sum(g); };
  hooks.parallel.sum_values = [&](std::span<double> v) { world.sum(v); };
  if (rank != 0) {
    hooks.progress = nullptr;  // rank 0 speaks for the job
    hooks.message = [](const std::string&) {};
  }

  // Every rank inspects the run folder (and reads the checkpoint) before rank 0 writes into it;
  // the sum is that barrier, and tells every rank whether all could start.
  std::optional<train::Trainer> trainer;
  std::exception_ptr failed;
  try {
    trainer.emplace(c, hooks);
  } catch (...) {
    failed = std::current_exception();
  }
  double failures[1] = {failed ? 1.0 : 0.0};
  world.sum(failures);
  if (failed) std::rethrow_exception(failed);  // the same message on each rank that failed
  if (failures[0] > 0) {
    throw Error("train: another rank could not start (its message is above); nothing was run");
  }
  if (rank == 0) {
    describe(*trainer, c);
    std::cerr << "train: " << ranks << " ranks (" << world.local_ranks() << " on this machine) x "
              << c.threads << " threads, global batch " << c.batch_size << "\n";
  }

  train::TrainingSummary s;
  try {
    s = trainer->run();
  } catch (const train::DivergedError&) {
    throw;  // every rank saw the same summed loss and gradient, so every rank stops here
  } catch (const std::exception& e) {
    // An error of this rank alone (a file it could not write or read): the others may be
    // waiting in an allreduce, so the whole job ends.
    std::fprintf(stderr, "seegrasp: error (rank %d of %d): %s\n", rank, ranks, e.what());
    std::fflush(stderr);
    world.abort(1);
  }

  // The ranks took the same steps from the same weights: their weights must be the same bits.
  const auto hashes = world.allgather({weights_hash(trainer->model().weights)});
  for (int r = 1; r < ranks; ++r) {
    if (hashes[std::size_t(r)] != hashes[0]) {
      throw Error("train: rank " + std::to_string(r) + " ended with other weights than rank 0 "
                  "(the allreduce gave the ranks different sums): the files are rank 0's");
    }
  }
  if (rank != 0) return;
  const parallel::ReductionStats& rs = reducer.stats();
  report(o, c, s,
         {.ranks = ranks,
          .threads_per_rank = c.threads,
          .allreduce_s = rs.seconds,
          .allreduce_wait_s = o.allreduce_timing ? rs.wait_seconds : -1.0,
          .allreduce_steps = rs.calls,
          .allreduce_calls = rs.allreduces,
          .allreduce_bytes = rs.bytes});
}
#endif

void run_train(const TrainOptions& o) {
  if (launcher_ranks() > 1) {
#if defined(SEEGRASP_HAVE_PARALLEL)
    run_train_mpi(o);
    return;
#else
    refuse_mpi_launch("train");
#endif
  }
  const train::TrainerConfig c = make_config(o);
  // Nothing sets the request in `seegrasp train` itself (SIGINT ends it as a kill does); a
  // program running the command in its own process does (stop_request.hpp).
  train::TrainerHooks hooks;
  hooks.cancel = &stop_requested();
  train::Trainer trainer(c, hooks);
  describe(trainer, c);
  const train::TrainingSummary s = trainer.run();
  if (s.cancelled) {
    throw_interrupted("train: interrupted after step " + std::to_string(s.steps) + "; " +
                      c.run_dir.string() + " keeps its last checkpoint: continue with --resume");
  }
  report(o, c, s, {});
}

}  // namespace

// "(default: 1e-4 paper, 0.001 quick)": a recipe field's value in both presets, read from them.
template <typename T>
std::string preset_default(T train::TrainerConfig::*field) {
  const train::TrainerConfig paper = train::TrainerConfig::for_preset("paper");
  const train::TrainerConfig quick = train::TrainerConfig::for_preset("quick");
  std::ostringstream out;
  out << "(default: " << paper.*field << " paper, " << quick.*field << " quick)";
  return out.str();
}

namespace {

// What is trained on, from what, into which folder.
void add_input_options(CLI::App* cmd, TrainOptions* o) {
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
}

// The optimiser's recipe; what a left-out option takes is the preset's.
void add_recipe_options(CLI::App* cmd, TrainOptions* o) {
  const train::TrainerConfig defaults;
  cmd->add_option("--optimizer", o->optimizer,
                  "adam or sgd (plain, no momentum) (default " +
                      std::string(train::optimizer_name(defaults.optimizer)) + ")")
      ->check(CLI::IsMember({"adam", "sgd"}));
  cmd->add_option("--lr", o->lr,
                  "Initial learning rate " + preset_default(&train::TrainerConfig::learning_rate));
  cmd->add_option("--lr-step", o->lr_step,
                  "Multiply the rate by --lr-gamma every this many epochs (stepped per epoch) " +
                      preset_default(&train::TrainerConfig::lr_step_epochs));
  cmd->add_option("--lr-gamma", o->lr_gamma,
                  "Factor of each rate step, in (0, 1] " + default_text(defaults.lr_gamma));
  cmd->add_option("--batch", o->batch,
                  "Pairs per optimiser step " + preset_default(&train::TrainerConfig::batch_size));
  auto* epochs = cmd->add_option("--epochs", o->epochs,
                                 "Passes over mask/train " +
                                     preset_default(&train::TrainerConfig::epochs));
  cmd->add_option("--steps", o->steps, "Optimiser steps in all (instead of --epochs)")
      ->excludes(epochs);
  cmd->add_option("--dropout", o->dropout,
                  "Dropout after each hidden layer's ReLU, in [0, 1) (default: the network's, 0 "
                  "for both presets)");
  cmd->add_flag("--no-shuffle", o->no_shuffle,
                "Batches in file order (mask/train's demos, samples in order) instead of a "
                "seeded permutation per epoch");
  cmd->add_option("--seed", o->seed,
                  "Seeds the initial weights, the order and dropout " + default_text(defaults.seed))
      ->check(seed_number());
  cmd->add_option("--precision", o->precision,
                  "What the training steps multiply in: fp32, or bf16 (mixed precision: the "
                  "convolutions' and the head's products on bfloat16 operands with float32 sums, "
                  "float32 weights, optimiser state and loss; CPUs with AVX-512 BF16 only). "
                  "Recorded in RUN/config.json and the model's metadata; validation and the "
                  "model stay float32 (default: the fastest this CPU supports, " +
                      std::string(nn::training_precision_name(nn::fastest_training_precision())) +
                      " here)")
      ->check(CLI::IsMember({"fp32", "bf16"}));
}

// Threads, resuming, checkpoints, validation and logging.
void add_run_options(CLI::App* cmd, TrainOptions* o) {
  const train::TrainerConfig defaults;
  cmd->add_option("--threads", o->threads,
                  "Compute threads (of each rank under mpirun); 0 = all cores (OMP_NUM_THREADS "
                  "if set; under mpirun the rank's cores, shared with the machine's other "
                  "ranks). The result does not depend on it " + default_text(defaults.threads))
      ->check(CLI::Range(0, 256));
  cmd->add_flag("--resume", o->resume,
                "Continue the run in --out from its checkpoint (or start it if it has none); "
                "the configuration must be the one it was started with");
  cmd->add_option("--checkpoint-every", o->checkpoint_every,
                  "Also checkpoint every this many steps; 0 = only after each epoch and "
                  "validation " + preset_default(&train::TrainerConfig::checkpoint_every_steps));
  cmd->add_option("--validate-every", o->validate_every,
                  "Also validate every this many steps; 0 = after each epoch and at the end " +
                      default_text(defaults.validate_every_steps));
  cmd->add_option("--log-every", o->log_every,
                  "A row of log.csv every this many steps " +
                      preset_default(&train::TrainerConfig::log_every_steps));
  cmd->add_option("--json", o->json,
                  "Also write a JSON summary (losses, pairs/s, peak RSS) to FILE; - prints it");
}

// Under mpirun.
void add_mpi_options(CLI::App* cmd, TrainOptions* o) {
  cmd->add_option("--bucket-mb", o->bucket_mb,
                  "Under mpirun: gradients are summed with MPI_Allreduce in buckets of this "
                  "many MB (small tensors packed together, large ones in pieces) (default 16)")
      ->check(CLI::Range(0.001, 4096.0));
  // For docs/scaling.md's measurement: a barrier before each allreduce, so its time is the
  // reduction alone (the wait for the slowest rank is reported apart).
  cmd->add_flag("--allreduce-timing", o->allreduce_timing)->group("");
  // For the resume tests: stop after this many steps as a kill would (no checkpoint, no model).
  cmd->add_option("--stop-after-steps", o->stop_after_steps)->group("");
}
}  // namespace

void add_train_command(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  auto* cmd = app.add_subcommand(
      "train",
      "Train the policy network on a dataset (supervised imitation, MSE loss). Writes "
      "RUN/config.json, RUN/log.csv, RUN/checkpoint.safetensors, RUN/model.safetensors (best on "
      "mask/valid) and RUN/last.safetensors. Killed runs continue with --resume and end "
      "bit-identical to an uninterrupted run. Options left out take the preset's recipe. "
      "Under `mpirun -np N` (a build with MPI): synchronous data-parallel training, each rank "
      "computing its slice of every global batch; the same batch, rate and order as one "
      "process, rank 0 writes the files, --resume works with another N (docs/scaling.md).");
  add_input_options(cmd, o.get());
  add_recipe_options(cmd, o.get());
  add_run_options(cmd, o.get());
  add_mpi_options(cmd, o.get());
  cmd->callback([o] { run_train(*o); });
}

}  // namespace seegrasp::cli
