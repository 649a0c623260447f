#include "seegrasp/dagger/rollouts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/eval/episode_runner.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/expert/demo_generator.hpp"

namespace seegrasp::dagger {

namespace {

std::uint64_t coin_seed(std::uint64_t stream, std::size_t index) {
  std::uint64_t state = stream ^ 0x6461676765722d63ULL;  // "dagger-c"
  state = splitmix64(state) + index;
  return splitmix64(state);
}

template <std::size_t N>
void append(std::vector<double>& out, const std::array<double, N>& values) {
  out.insert(out.end(), values.begin(), values.end());
}

void append(std::vector<double>& out, const Eigen::Vector3d& v) {
  out.insert(out.end(), {v.x(), v.y(), v.z()});
}

// One episode's samples, filled tick by tick from the mixture's latest call.
class EpisodeRecording final : public eval::TickObserver {
 public:
  explicit EpisodeRecording(double max_width) : max_width_(max_width) {}

  void start(const MixturePolicy* policy, double radius, double object_width) {
    policy_ = policy;
    demo.ball_radius = radius;
    object_width_ = object_width;
  }

  void on_tick(const eval::TickView& view) override {
    if (policy_ == nullptr) return;
    const MixtureCall& call = policy_->last_call();
    if (call.calls == seen_) return;  // the network did not run this tick
    seen_ = call.calls;
    if (demo.target_image.empty()) {
      // The target this episode's controller was given: the default disc, or on one bracket
      // the object's size-class disc (EpisodeRunner sets it before the first tick).
      cv::Mat target = view.controller.target_image();
      if (!target.isContinuous()) target = target.clone();
      demo.target_image.assign(target.data, target.data + target.total() * target.elemSize());
    }
    const cv::Mat& image = policy_->last_image();
    const std::size_t bytes = image.total() * image.elemSize();
    demo.current_images.insert(demo.current_images.end(), image.data, image.data + bytes);
    demo.actions.insert(demo.actions.end(), call.label.normalized.begin(),
                        call.label.normalized.end());
    std::array<double, 4> e2{};
    for (std::size_t i = 0; i < 4; ++i) {
      const double e = double(call.network[i]) - double(call.label.normalized[i]);
      e2[i] = e * e;
    }
    if (policy_->turns_hand()) {
      // Normalised over the model's yaw range, which check_pair holds equal to the dataset's.
      const float yaw = policy_->label_normalization().yaw_to_normalized(call.label_yaw_rate);
      demo.yaw_actions.push_back(std::clamp(yaw, 0.0f, 1.0f));
    }
    squared_errors.push_back(e2);
    expert_acted.push_back(call.expert_acted);

    const sim::World& world = view.world;
    dataset::DemoStates& s = demo.states;
    const sim::JointVector q = world.q();
    s.joint_positions.insert(s.joint_positions.end(), q.data(), q.data() + q.size());
    append(s.tcp_pose, expert::pose_to_array(world.base_T_tcp()));
    append(s.camera_pose, expert::pose_to_array(world.base_T_camera()));
    append(s.ball_position, world.base_p_object());
    // The label in physical units, as the generator stores it: the width between this object's
    // w_s (its width across the fingers; 2 R for a sphere) and the dataset's fully open w_max.
    const double width = object_width_ + call.label.width_fraction * (max_width_ - object_width_);
    append(s.command, std::array<double, 4>{call.label.velocity.x(), call.label.velocity.y(),
                                            call.label.velocity.z(), width});
    s.time.push_back(world.time());
    ++demo.num_samples;
  }

  // Keeps every k-th sample (k = ceil(n / max_samples)) of an episode longer than max_samples:
  // spread over the episode, the approach and what came after both stay.
  void decimate(std::size_t max_samples) {
    const std::size_t n = demo.num_samples;
    if (max_samples == 0 || n <= max_samples) return;
    const std::size_t k = (n + max_samples - 1) / max_samples;
    const std::size_t bytes = demo.current_images.size() / n;
    auto thin = [&](auto& rows, std::size_t width) {
      std::size_t out = 0;
      for (std::size_t i = 0; i < n; i += k, ++out) {
        std::copy_n(rows.begin() + static_cast<std::ptrdiff_t>(i * width), width,
                    rows.begin() + static_cast<std::ptrdiff_t>(out * width));
      }
      rows.resize(out * width);
      return out;
    };
    demo.num_samples = thin(demo.current_images, bytes);
    thin(demo.actions, dataset::kActionDim);
    if (!demo.yaw_actions.empty()) thin(demo.yaw_actions, 1);
    dataset::DemoStates& s = demo.states;
    thin(s.joint_positions, dataset::kJointDim);
    thin(s.tcp_pose, dataset::kPoseDim);
    thin(s.camera_pose, dataset::kPoseDim);
    thin(s.ball_position, dataset::kBallPositionDim);
    thin(s.command, dataset::kCommandDim);
    thin(s.time, 1);
    thin(squared_errors, 1);
    std::vector<char> acted(expert_acted.begin(), expert_acted.end());
    thin(acted, 1);
    expert_acted.assign(acted.begin(), acted.end());
  }

  dataset::Demo demo;
  std::vector<std::array<double, 4>> squared_errors;  // per sample: (network - label)^2
  std::vector<bool> expert_acted;                     // per sample

 private:
  double max_width_;
  double object_width_ = 0.0;
  const MixturePolicy* policy_ = nullptr;
  std::uint64_t seen_ = 0;
};

}  // namespace

std::uint64_t rollout_eval_seed(std::uint64_t stream, std::size_t index,
                                std::uint64_t held_out_seed) {
  std::uint64_t state = stream ^ 0x6461676765722d72ULL;  // "dagger-r"
  state = splitmix64(state) + index;
  std::uint64_t seed = splitmix64(state);
  if (seed == held_out_seed) ++seed;
  return seed;
}

namespace {

void check_request(const RolloutRequest& request) {
  if (!request.model) throw ConfigError("roll_out: model is null: expected the learner");
  request.mixture.validate();
  const std::size_t n_scenarios = request.scenarios.size();
  if (n_scenarios == 0) throw ConfigError("roll_out: no scenarios: expected at least one");
  if (request.episodes < static_cast<int>(n_scenarios)) {
    throw ConfigError("roll_out: episodes = " + std::to_string(request.episodes) +
                      ": expected at least one per scenario (" + std::to_string(n_scenarios) + ")");
  }
}

// One scenario's share of the rollouts: evaluation's runner drives the mixed policy, every
// episode recorded by its own observer.
class ScenarioRollout {
 public:
  ScenarioRollout(const RolloutRequest& request, std::size_t j, int count, int done_before)
      : request_(request), j_(j), count_(count), done_before_(done_before) {
    config_ = request.scenarios[j].apply(request.episode, request.max_time_s);
    config_.controller = eval::ControllerKind::Policy;
    config_.model = request.model_path;
    config_.episodes = count;
    config_.seed = rollout_eval_seed(request.stream, j, request.held_out_seed);
  }

  // Runs the episodes and hands each recorded demo (decimated, with the target its controller
  // had) to `sink`; adds every sample's squared errors to `squared_error`.
  ScenarioRollouts run(const std::function<void(dataset::Demo&&)>& sink,
                       std::array<double, 4>& squared_error) {
    // The opening the runner gives the controller and the dataset's width labels mean: the
    // model's (as evaluation reads it; a model without a recorded setup gets the defaults).
    const nn::ModelSetup setup = request_.model->setup.value_or(nn::ModelSetup{});
    const double max_width =
        eval::sampling_config(config_, request_.model->architecture.input_size, &setup)
            .gripper_max_width;
    recordings_.reserve(static_cast<std::size_t>(count_));
    for (int i = 0; i < count_; ++i)
      recordings_.push_back(std::make_unique<EpisodeRecording>(max_width));
    const eval::Evaluation evaluation = eval::evaluate(config_, options());
    ScenarioRollouts stats;
    stats.scenario = request_.scenarios[j_].name();
    stats.eval_seed = config_.seed;
    stats.episodes = count_;
    stats.successes = evaluation.aggregate.successes;
    stats.aggregate = evaluation.aggregate;
    for (std::unique_ptr<EpisodeRecording>& recording : recordings_) {
      if (recording->demo.num_samples == 0) continue;
      recording->decimate(static_cast<std::size_t>(request_.max_samples_per_episode));
      for (const std::array<double, 4>& e2 : recording->squared_errors) {
        for (std::size_t i = 0; i < 4; ++i) squared_error[i] += e2[i];
      }
      for (bool acted : recording->expert_acted) stats.expert_ticks += acted;
      stats.pairs += recording->demo.num_samples;
      ++stats.demos;
      sink(std::move(recording->demo));
      recording.reset();
    }
    return stats;
  }

 private:
  // Each episode's policy is the learner mixed with the expert, its coins drawn from a stream
  // of the scenario's, and its recording observes every tick.
  eval::EvaluateOptions options() {
    const std::uint64_t coins = coin_seed(request_.stream, j_);
    eval::EvaluateOptions options;
    options.prepare_episode = [this, coins](std::uint64_t index, eval::EpisodeOptions& episode) {
      EpisodeRecording* recording = recordings_[static_cast<std::size_t>(index)].get();
      episode.observer = recording;
      episode.make_policy = [this, recording, coins](const eval::PolicyRequest& r) {
        auto policy = std::make_unique<MixturePolicy>(request_.model, request_.mixture, r.truth,
                                                      Rng::for_item(coins, r.index));
        recording->start(policy.get(), r.ball_radius, r.object_width);
        return std::unique_ptr<control::Policy>(std::move(policy));
      };
    };
    if (request_.on_progress) {
      options.on_progress = [this](int done, int) {
        request_.on_progress(done_before_ + done, request_.episodes);
      };
    }
    return options;
  }

  const RolloutRequest& request_;
  const std::size_t j_;
  const int count_, done_before_;
  eval::EvalConfig config_;
  std::vector<std::unique_ptr<EpisodeRecording>> recordings_;
};

}  // namespace

RolloutSummary roll_out(const RolloutRequest& request,
                        const std::function<void(dataset::Demo&&)>& sink) {
  check_request(request);
  const std::size_t n_scenarios = request.scenarios.size();
  RolloutSummary summary;
  std::array<double, 4> squared_error{};
  int done_before = 0;
  for (std::size_t j = 0; j < n_scenarios; ++j) {
    const int per = request.episodes / static_cast<int>(n_scenarios);
    const int count =
        per + (static_cast<int>(j) < request.episodes % static_cast<int>(n_scenarios));
    const ScenarioRollouts stats =
        ScenarioRollout(request, j, count, done_before).run(sink, squared_error);
    done_before += count;
    summary.demos += stats.demos;
    summary.pairs += stats.pairs;
    summary.expert_ticks += stats.expert_ticks;
    summary.scenarios.push_back(stats);
  }
  double total = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    summary.learner_mse[i] = summary.pairs > 0 ? squared_error[i] / double(summary.pairs)
                                               : std::numeric_limits<double>::quiet_NaN();
    total += summary.learner_mse[i];
  }
  summary.learner_loss = total / 4.0;
  return summary;
}

}  // namespace seegrasp::dagger
