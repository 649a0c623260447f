// A round's training: the previous round's model trained further on the round's aggregate
// dataset, in the trainer's own run folder (so that a killed run resumes from its checkpoint).
#include "dagger_run_impl.hpp"
#include "seegrasp/train/trainer.hpp"

namespace seegrasp::dagger {

namespace fs = std::filesystem;
using detail::Json;
using detail::mix;
using detail::number;
using detail::read_json;
using detail::write_json;

std::optional<Json> DaggerRun::Impl::retrain(int k) {
  const fs::path dir = round_dir(k);
  const fs::path done = dir / "trained.json";
  if (fs::exists(done)) return read_json(done);
  train::TrainerConfig t = train::TrainerConfig::for_preset("quick");
  t.dataset = dir / "dataset.h5";
  t.init = learner(k);
  t.run_dir = dir / "train";
  t.optimizer = train::OptimizerKind::Adam;
  t.learning_rate = config.retrain.learning_rate;
  t.lr_step_epochs = config.retrain.lr_step_epochs;
  t.lr_gamma = config.retrain.lr_gamma;
  t.batch_size = config.retrain.batch_size;
  t.epochs = config.retrain.epochs;
  t.seed = mix(config.seed, detail::kTrainSalt, k);
  t.threads = config.threads;
  t.checkpoint_every_steps = config.checkpoint_every_steps;
  t.resume = fs::exists(t.run_dir / "config.json");
  t.stop_after_steps = hooks.stop_training_after_steps;
  say("round " + std::to_string(k) + ": " + (t.resume ? "resuming training" : "training") +
      " from " + t.init.string() + " on " + t.dataset.string() + " (" + std::to_string(t.epochs) +
      " epochs)");
  train::TrainerHooks th;
  th.progress = hooks.progress;
  th.message = hooks.message;
  train::Trainer trainer(t, th);
  const train::TrainingSummary s = trainer.run();
  if (s.stopped_early) return std::nullopt;
  Json j;
  j["steps"] = s.steps;
  j["epochs"] = s.epochs;
  j["best_valid_loss"] = number(s.best_valid_loss);
  j["best_step"] = s.best_step;
  j["final_valid_loss"] = number(s.final_validation.loss);
  j["final_train_loss"] = number(s.final_train_loss);
  j["train_pairs_per_s"] = s.train_pairs_per_s;
  j["train_s"] = s.wall_s;
  write_json(done, j);
  return j;
}

}  // namespace seegrasp::dagger
