#pragma once
// What a DAgger run does (docs/dagger.md): the starting policy and its demonstrations, the
// rounds (how many, how many rollouts each, the expert's share beta), the scenarios the learner
// is rolled out in, the held-out evaluation after every round, and the retraining recipe.
//
//   dagger::DaggerConfig config;
//   config.model = "demo/model.safetensors";
//   config.dataset = "demo/dataset.h5";
//   config.run_dir = "runs/dagger";
//   config.validate();
//   dagger::DaggerRun(config).run();     // dagger_run.hpp
//
// Fields split as the trainer's do: result fields decide what the run produces, and a resumed run
// refuses a config that differs in one of them (the starting model and dataset are compared by
// their contents, not their paths); control fields (rounds, run_dir, threads, resume) may change
// between a run and its resumption: a finished run grows by more rounds.
//
// Units: m/s, deg, s as the names say. Threading: plain values.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/eval/eval_config.hpp"

namespace seegrasp::dagger {

// One scenario of the rollouts or the held-out evaluation: one of evaluation's scenarios
// (eval_config.hpp) with its parameter. Written and parsed as
//   static | side | precision | dynamic:<speed in mm/s> | fov:<deg>
// ("fov:135" is the static scenario with a 135 deg camera; "precision" the static scenario under
// paper §5.5's protocol; "dynamic:0.05" the ball moving at 0.05 m/s, lines and circles alternating).
struct ScenarioSpec {
  eval::Scenario scenario = eval::Scenario::StaticTable;
  bool precision = false;
  double target_speed = 0.0;  // m/s, dynamic only, in (0, 1.7]
  double fov_deg = 0.0;            // 0 = the evaluation's default camera (70 deg)

  std::string name() const;  // the text above, e.g. "dynamic:0.05"
  // `base` with this scenario's fields set (scenario, precision, target_speed, fov_deg) and its
  // episode length: `max_time_s` if > 0, else seegrasp eval's default for the scenario (8 s;
  // dynamic 10 s; precision 12 s), so that figures mean what `seegrasp eval` means.
  eval::EvalConfig apply(eval::EvalConfig base, double max_time_s = 0.0) const;
  bool operator==(const ScenarioSpec&) const = default;
};

// Throws ConfigError naming `where` and the accepted forms.
ScenarioSpec parse_scenario_spec(std::string_view text, std::string_view where);
// A comma-separated list of specs ("static,dynamic:0.05,fov:135"); at least one, none twice.
std::vector<ScenarioSpec> parse_scenario_list(std::string_view text, std::string_view where);
std::string scenario_list_name(const std::vector<ScenarioSpec>& specs);

// How each round retrains: from the previous round's model, on the whole aggregate dataset.
struct RetrainConfig {
  int epochs = 2;               // passes over the aggregate's mask/train per round, >= 1
  double learning_rate = 5e-4;  // Adam, initial rate of each round
  int lr_step_epochs = 1;       // the rate is multiplied by lr_gamma every lr_step_epochs epochs
  double lr_gamma = 0.5;        // (0, 1]
  int batch_size = 64;          // >= 1
  // Throws ConfigError naming the field.
  void validate() const;
};

struct DaggerConfig {
  // ---- result fields ------------------------------------------------------------------------
  std::filesystem::path model;    // the policy before round 1 (seegrasp train's model file)
  std::filesystem::path dataset;  // the demonstrations it was trained on; read, never written

  int rounds = 3;                // >= 1; a control field: a finished run may be extended
  int episodes_per_round = 150;  // rollouts per round, spread evenly over `rollouts`, >= 1
  // Round k (1, 2, ...) lets the expert act on a tick with probability beta^k (Ross et al.'s
  // beta_i = p^(i-1), with the initial dataset as their round 1), in [0, 1].
  double beta = 0.5;
  std::uint64_t seed = 0;  // rollout streams, coins, splits and training seeds
  std::vector<ScenarioSpec> rollouts = default_rollouts();
  // The expert's labels include the object's velocity (expert/expert_label.hpp).
  bool feed_forward = true;
  // A rollout with more recorded ticks keeps an evenly spaced subset of this many (every k-th,
  // k = ceil(n / max)), or all of them (0). A mixed precision rollout rarely comes to rest and
  // records all its 300 ticks, most of them at the goal (55% of a default round's pairs).
  int max_samples_per_episode = 0;
  // Of each round's new demonstrations, this fraction joins mask/valid (the rest mask/train);
  // the starting dataset's split is kept as it is. In [0, 1).
  double valid_fraction = 0.1;
  RetrainConfig retrain;

  // The held-out evaluation, run on the starting policy (row 0) and after every round.
  std::vector<ScenarioSpec> evaluation = default_evaluation();
  int eval_episodes = 100;  // per scenario, >= 1
  // The evaluation stream (as `seegrasp eval --seed`); rollout streams are derived from `seed`
  // and are never equal to it, so the evaluation's starts are never rolled out.
  std::uint64_t eval_seed = 1;
  // Episode settings shared by rollouts and evaluation (limits, success rule, latency, ...);
  // scenario, controller, model, episodes, seed, fov_deg, target_speed, precision, max_time_s
  // and threads are set per scenario.
  eval::EvalConfig episode;
  double max_time_s = 0.0;  // s per episode; 0 = seegrasp eval's default per scenario

  // ---- control fields -----------------------------------------------------------------------
  std::filesystem::path run_dir;  // the run folder (created if missing); required
  int threads = 0;                // rollout, evaluation and training threads; 0 = all cores
  // Training also checkpoints every this many steps (and after every epoch), >= 0.
  std::int64_t checkpoint_every_steps = 200;
  bool resume = false;  // continue the run in run_dir

  static std::vector<ScenarioSpec> default_rollouts();
  static std::vector<ScenarioSpec> default_evaluation();

  // Throws ConfigError naming the field ("DaggerConfig.beta = 2: expected ...").
  void validate() const;
};

// The result fields as canonical JSON (for RUN/config.json and resume checks): every field but
// the control fields and the two starting files (which the run compares by content).
std::string result_fields_json(const DaggerConfig& config);

}  // namespace seegrasp::dagger
