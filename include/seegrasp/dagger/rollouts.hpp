#pragma once
// One round's data collection: the learner, mixed with the expert (mixture_policy.hpp), drives
// the simulated Panda through eval's EpisodeRunner -- the same starts, scenarios, controller
// limits, 1 kHz filter and success rule as `seegrasp eval` -- and every tick on which the network
// ran becomes a sample: the image the network saw, the expert's label for that state
// (expert/expert_label.hpp), and the states in the dataset's layout. One episode = one
// demonstration.
//
// Which ticks are recorded: those on which the controller called its policy (an episode longer
// than max_samples_per_episode keeps an evenly spaced subset). A frame without a
// detection (the ball out of view, or too small) gives the controller nothing to draw: it ramps
// to zero velocity as "no target" and never calls the network, so there is no input to label
// and nothing is recorded (the episode ends as "lost the target" after a second of that). A ball
// cut by the image border is detected, drawn, and labelled at its true pose. After the stop rule
// latches (Converged) the network is not consulted any more either.
//
// Reproducibility: scenario j's episodes use the evaluation stream rollout_eval_seed(stream, j)
// and the coins Rng::for_item(coin seed of (stream, j), episode), so the demonstrations depend
// on (request, scenario, episode) only -- not on the thread count.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "seegrasp/dagger/dagger_config.hpp"
#include "seegrasp/dagger/mixture_policy.hpp"
#include "seegrasp/dataset/demo.hpp"
#include "seegrasp/eval/eval_config.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::dagger {

struct RolloutRequest {
  std::shared_ptr<const nn::Model> model;  // the learner
  std::filesystem::path model_path;        // its file (the evaluation reads it for gamma, e_w)
  MixtureConfig mixture;                   // beta, the expert's field and label range
  std::vector<ScenarioSpec> scenarios;     // at least one
  // Episodes in all, spread over the scenarios in order: each gets episodes / S, the first
  // episodes % S one more. >= the number of scenarios.
  int episodes = 0;
  std::uint64_t stream = 0;         // this round's stream
  std::uint64_t held_out_seed = 1;  // the evaluation seed rollouts must never use
  eval::EvalConfig episode;         // shared episode settings and threads
  double max_time_s = 0.0;          // s; 0 = the scenario's default (ScenarioSpec::apply)
  // An episode with more recorded samples keeps every k-th, k = ceil(n / max): a precision
  // rollout that never comes to rest would fill a round with 300 near-identical frames at the
  // goal. 0 = keep all.
  int max_samples_per_episode = 0;
  // Called from the calling thread (episodes done, in all).
  std::function<void(int done, int total)> on_progress{};
};

struct ScenarioRollouts {
  std::string scenario;         // ScenarioSpec::name()
  std::uint64_t eval_seed = 0;  // the evaluation stream its episodes used
  int episodes = 0;
  int successes = 0;  // of the mixed policy, by evaluation's success rule
  int demos = 0;      // episodes that recorded at least one sample
  std::uint64_t pairs = 0;
  std::uint64_t expert_ticks = 0;  // recorded ticks on which the expert acted
  eval::Aggregate aggregate;       // evaluation's aggregate of the mixed policy's episodes
};

struct RolloutSummary {
  std::vector<ScenarioRollouts> scenarios;
  int demos = 0;
  std::uint64_t pairs = 0;
  std::uint64_t expert_ticks = 0;
  // The learner's error on the states it reached, before training on them: mean over the
  // recorded pairs of (network output - expert label)^2, normalised label units, per output
  // [vx, vy, vz, width] and over all four (the training loss's definition). NaN without pairs.
  std::array<double, 4> learner_mse{};
  double learner_loss = 0.0;
};

// The evaluation seed of scenario `index` for round stream `stream`: a fixed mix, never equal to
// `held_out_seed` (the rare collision steps to the next value).
std::uint64_t rollout_eval_seed(std::uint64_t stream, std::size_t index,
                                std::uint64_t held_out_seed);

// Runs the rollouts and hands each demonstration to `sink` in order (scenario by scenario,
// episode by episode; episodes without a recorded sample are skipped), from the calling thread.
// Memory holds one scenario's demonstrations at a time. Throws ConfigError for a bad request, and
// what eval::evaluate and `sink` throw.
RolloutSummary roll_out(const RolloutRequest& request,
                        const std::function<void(dataset::Demo&&)>& sink);

}  // namespace seegrasp::dagger
