#pragma once
// DaggerRun's state and its jobs, one file each: the starting pair and the run folder's identity
// (run_identity.cpp), a round's rollouts (round_rollouts.cpp), training (round_training.cpp)
// and held-out evaluation (round_evaluation.cpp), and the round loop (dagger_run.cpp). Private
// to seegrasp::dagger.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "run_files.hpp"
#include "seegrasp/dagger/aggregate_dataset.hpp"
#include "seegrasp/dagger/dagger_run.hpp"
#include "seegrasp/dagger/rollouts.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::dagger {

struct DaggerRun::Impl {
  DaggerConfig config;
  DaggerHooks hooks;
  std::string model_hash;
  std::string dataset_hash;
  std::string dataset_digest;  // Reader::content_digest() of the starting dataset
  std::size_t initial_demos = 0;
  std::vector<std::uint32_t> initial_valid;  // the starting dataset's mask/valid, renumbered

  // Validates the config, fingerprints the starting files, checks that they belong together
  // and inspects the run folder (run_identity.cpp).
  Impl(DaggerConfig c, DaggerHooks h);

  std::filesystem::path round_dir(int k) const {
    return config.run_dir / ("round_" + std::to_string(k));
  }
  std::filesystem::path learner(int k) const {  // the policy rolled out in round k
    return k <= 1 ? config.model : round_dir(k - 1) / "train" / "model.safetensors";
  }
  std::filesystem::path dataset_of(int k) const {  // the dataset round k's policy trained on
    return k == 0 ? config.dataset : round_dir(k) / "dataset.h5";
  }

  void say(const std::string& text) const {
    if (hooks.message) {
      hooks.message(text);
    } else if (hooks.progress != nullptr) {
      std::fprintf(hooks.progress, "dagger: %s\n", text.c_str());
      std::fflush(hooks.progress);
    }
  }
  void after(int round, Phase phase) const {
    if (hooks.after_phase) hooks.after_phase(round, phase);
  }

  // run_identity.cpp: the starting pair and the run folder.
  static double funnel_slope_of(const std::string& env_args, const std::string& name);
  // The model must speak the dataset's language: its images and its labels.
  void check_pair(const nn::Model& model, const dataset::Reader& reader,
                  const std::string& model_name) const;
  detail::Json identity() const;  // config.json
  // A folder holding a run is resumed only with config.resume and the same identity.
  void inspect_folder() const;

  // round_rollouts.cpp: round k's rollouts and aggregate dataset; returns the rollout summary
  // as stored (rollouts.json).
  detail::Json rollouts(int k);
  detail::Json rollout_record(int k, double beta, const std::filesystem::path& learner_path) const;
  void check_fixed_target(const nn::Model& model, const AggregateDataset& aggregate, int k) const;
  RolloutRequest rollout_request(int k, double beta, std::shared_ptr<const nn::Model> model,
                                 const std::filesystem::path& learner_path) const;
  detail::Json rollout_json(int k, double beta, const std::filesystem::path& learner_path,
                            const RolloutSummary& summary) const;

  // round_training.cpp: round k's training; returns the stored summary (trained.json), or
  // nullopt when stopped early (tests).
  std::optional<detail::Json> retrain(int k);

  // round_evaluation.cpp: the held-out evaluation of `model` into round k's eval folder (files
  // that exist are kept), and round 0 (the starting policy).
  eval::EvalConfig held_out(const ScenarioSpec& s, const std::filesystem::path& model) const;
  void evaluate_round(int k, const std::filesystem::path& model, RoundRow& row);
  RoundRow round_zero();

  // dagger_run.cpp: the round loop.
  DaggerSummary run();
  // Round k >= 1 from what its phases committed; nullopt when training stopped early.
  std::optional<RoundRow> round(int k);
  void write_round(const RoundRow& row, std::vector<RoundRow>& rows);
};

namespace detail {

// The MSE (normalised units, mean of the 4 outputs) of `model` on the samples of `demos`, on
// one thread (round_evaluation.cpp).
double validation_loss(const nn::Model& model, const dataset::Reader& reader,
                       const std::vector<std::uint32_t>& demos);

}  // namespace detail

}  // namespace seegrasp::dagger
