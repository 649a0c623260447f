// A round's rollouts: the learner mixed with the expert on the rollout scenarios, every sample
// labelled by the expert and appended to a copy of the previous round's dataset.
#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>
#include <sstream>

#include "dagger_run_impl.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/dataset/audit.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::dagger {

namespace fs = std::filesystem;
using detail::Json;
using detail::mix;
using detail::number;

Json DaggerRun::Impl::rollouts(int k) {
  const fs::path dir = round_dir(k);
  const fs::path dataset_path = dir / "dataset.h5";
  const fs::path summary_path = dir / "rollouts.json";
  if (fs::exists(dataset_path) && fs::exists(summary_path)) return detail::read_json(summary_path);
  fs::create_directories(dir);
  const auto t0 = std::chrono::steady_clock::now();
  const double beta = std::pow(config.beta, k);
  const fs::path learner_path = learner(k);
  auto model = std::make_shared<const nn::Model>(nn::load_model(learner_path));
  const Json record = rollout_record(k, beta, learner_path);
  {
    const dataset::Reader previous(dataset_of(k - 1));
    check_pair(*model, previous, learner_path.string());
  }
  say("round " + std::to_string(k) + ": copying " + dataset_of(k - 1).string() + " into " +
      dataset_path.string());
  AggregateDataset aggregate(dataset_of(k - 1), dataset_path,
                             {.round_record = record.dump(),
                              .valid_fraction = config.valid_fraction,
                              .split_seed = mix(config.seed, detail::kSplitSalt, k)});
  check_fixed_target(*model, aggregate, k);

  RolloutRequest request = rollout_request(k, beta, model, learner_path);
  std::ostringstream beta_text;
  beta_text << beta;
  say("round " + std::to_string(k) + ": rolling out " + learner_path.string() + " with beta " +
      beta_text.str() + " (" + std::to_string(config.episodes_per_round) + " episodes over " +
      scenario_list_name(config.rollouts) + ")");
  Progress progress("round " + std::to_string(k) + " rollouts",
                    static_cast<std::uint64_t>(config.episodes_per_round), "episodes",
                    hooks.progress);
  request.on_progress = [&](int done, int) {
    progress.update(static_cast<std::uint64_t>(done),
                    std::to_string(aggregate.next_index() - aggregate.first_new_demo()) + " demos");
  };
  const RolloutSummary summary =
      roll_out(request, [&](dataset::Demo&& demo) { aggregate.add(std::move(demo)); });
  progress.finish(std::to_string(summary.pairs) + " pairs");

  Json j = rollout_json(k, beta, learner_path, summary);
  j["rollout_s"] = detail::seconds_since(t0);
  // rollouts.json first: a kill before the dataset's rename redoes both, identically.
  detail::write_json(summary_path, j);
  aggregate.finish();
  return j;
}

// What the aggregate dataset records of the round that made it.
Json DaggerRun::Impl::rollout_record(int k, double beta, const fs::path& learner_path) const {
  Json record;
  record["round"] = k;
  record["beta"] = beta;
  record["episodes"] = config.episodes_per_round;
  record["scenarios"] = scenario_list_name(config.rollouts);
  record["feed_forward"] = config.feed_forward;
  record["max_samples_per_episode"] = config.max_samples_per_episode;
  record["learner"] = learner_path.filename().string();
  record["learner_fnv1a64"] = dataset::fnv1a64_hex(read_file(learner_path, detail::kMaxModelBytes));
  record["seed"] = config.seed;
  return record;
}

// The rollouts' target image is the one evaluation draws; the dataset's must be the same. On one
// camera bracket each size class has its own disc (the dataset's demos differ by design), and the
// rollouts record the disc their controller was given, so there is no single image to compare.
void DaggerRun::Impl::check_fixed_target(const nn::Model& model, const AggregateDataset& aggregate,
                                         int k) const {
  if (model.setup && model.setup->bracket()) return;
  const nn::Architecture& a = model.architecture;
  cv::Mat target;
  vision::render_target_image({.size = a.input_size, .channels = a.input_channels()},
                              vision::TargetImageConfig{}, target);
  const std::vector<std::uint8_t> bytes(target.data,
                                        target.data + target.total() * target.elemSize());
  if (aggregate.shared_target() != bytes) {
    throw ConfigError(dataset_of(k - 1).string() +
                      ": its demonstrations' target image is not the fixed target disc the "
                      "controller and the evaluation use: expected a dataset from seegrasp "
                      "generate with the default target");
  }
}

RolloutRequest DaggerRun::Impl::rollout_request(int k, double beta,
                                                std::shared_ptr<const nn::Model> model,
                                                const fs::path& learner_path) const {
  RolloutRequest request;
  request.model = model;
  request.model_path = learner_path;
  request.mixture.beta = beta;
  request.mixture.feed_forward = config.feed_forward;
  const nn::ModelSetup setup = model->setup.value_or(nn::ModelSetup{});
  const expert::GeneratorConfig sampling =
      eval::sampling_config(config.episode, model->architecture.input_size, &setup);
  request.mixture.field = sampling.field;
  request.mixture.velocity_limit = sampling.velocity_limit;
  request.scenarios = config.rollouts;
  request.episodes = config.episodes_per_round;
  request.stream = mix(config.seed, detail::kRolloutSalt, k);
  request.held_out_seed = config.eval_seed;
  request.episode = config.episode;
  request.episode.threads = config.threads;
  request.max_time_s = config.max_time_s;
  request.max_samples_per_episode = config.max_samples_per_episode;
  return request;
}

// rollouts.json without its wall time.
Json DaggerRun::Impl::rollout_json(int k, double beta, const fs::path& learner_path,
                                   const RolloutSummary& summary) const {
  Json j;
  j["round"] = k;
  j["beta"] = beta;
  j["learner"] = learner_path.string();
  j["episodes"] = config.episodes_per_round;
  j["demos"] = summary.demos;
  j["pairs"] = summary.pairs;
  j["expert_ticks"] = summary.expert_ticks;
  j["learner_loss"] = number(summary.learner_loss);
  j["learner_mse"] = {number(summary.learner_mse[0]), number(summary.learner_mse[1]),
                      number(summary.learner_mse[2]), number(summary.learner_mse[3])};
  Json per = Json::array();
  for (const ScenarioRollouts& s : summary.scenarios) {
    per.push_back({{"scenario", s.scenario},
                   {"eval_seed", s.eval_seed},
                   {"episodes", s.episodes},
                   {"successes", s.successes},
                   {"demos", s.demos},
                   {"pairs", s.pairs},
                   {"expert_ticks", s.expert_ticks}});
  }
  j["scenarios"] = per;
  return j;
}

}  // namespace seegrasp::dagger
