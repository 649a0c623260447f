#pragma once
// One closed-loop episode, driven exactly as an integrator drives a robot through the public
// controller API (docs/integration.md), with the simulated Panda as the robot:
//
//   every 25 Hz tick (40 ms), the approach:
//     camera: ObservationSource::observe(world) -> control::Observation (observation_source.hpp:
//             today the object's exact silhouette as a coverage mask)
//     network thread: Controller::tick(observation, period) -> Command (camera frame)
//     1 kHz loop: every ms CommandFilter::update(latest command, base_R_camera now, 1 ms) ->
//             base-frame velocity; the fingers follow the command's width (virtual gripper: set
//             kinematically; physical: move(width, max_width_speed))
//     arm:    every physics step (4 ms at 250 Hz), World::substep(mean of its four 1 kHz
//             outputs, base frame)
//   the judge (grasp_judge.hpp) watches every tick and, physical, every physics step;
//   physical gripper, once the grasp is triggered: the integrator's program (grasp_program.hpp)
//     grasp with force, lift 10 cm at 5 cm/s, hold 2 s, through the same 1 kHz filter;
//   then the metrics post-processing (episode_metrics.hpp).
//
// The command reaches the 1 kHz loop EvalConfig::latency_s after its frame (0: at once). The arm
// follows the filter at the physics rate (4 ms), not at 1 kHz: within a step the Cartesian
// controller holds the step's mean velocity, as a robot's own interpolation would. The filter's
// own output (what a Franka would receive) is measured exactly: peak_*_command.
//
// Starts: expert::DemoGenerator::sample_start on start_stream_seed(config.seed), episode `index`
// (its ring and angle slot follow from the index, its object from a stream of its own); the
// camera is mounted the object's stopping distance behind the pads (World::set_camera_reach) and
// the joint configuration solved with the same IK call and seed the generator uses. Everything
// else drawn per episode (tilt azimuth, motion direction, the object's mass and friction) comes
// from Rng::for_item of another fixed mix of the seed. An episode's result therefore depends on
// (config, index) only, not on the thread or the episodes before.
//
// Threading: a runner owns its World and sampler: one per thread.
#include <cstdint>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>

#include "seegrasp/control/command.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/eval/episode_result.hpp"
#include "seegrasp/eval/eval_config.hpp"
#include "seegrasp/eval/expert_policy.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/sim/robot_description.hpp"
#include "seegrasp/sim/world.hpp"

namespace seegrasp::eval {

// What a TickObserver sees after each tick's command was computed (before the arm moved).
struct TickView {
  const sim::World& world;
  const control::Controller& controller;
  const control::Command& command;
  const cv::Mat& mask;  // the camera image this tick (ObservationSource::last_image)
  const EpisodeResult& episode;  // the draw and the trace so far
};

class TickObserver {
 public:
  virtual ~TickObserver() = default;
  virtual void on_tick(const TickView& view) = 0;
};

// What a policy factory is given for one episode (EpisodeOptions::make_policy).
struct PolicyRequest {
  std::uint64_t index = 0;     // the episode
  vision::IconicConfig input;  // the iconic image the controller draws (EpisodeRunner::input())
  // The runner's ground truth for the frame being ticked, written before every tick; valid for
  // the whole episode (the policy lives no longer than the episode's Controller).
  const GroundTruth* truth = nullptr;
  double ball_radius = 0.0;   // m, the expert field's scale (DemoStart::ball_radius)
  double object_width = 0.0;  // m, w_s: the object's width across the fingers at the goal
};
using PolicyFactory = std::function<std::unique_ptr<control::Policy>(const PolicyRequest&)>;

struct EpisodeOptions {
  bool keep_trace = false;            // fill EpisodeResult::ticks and ::synergy
  TickObserver* observer = nullptr;   // called every tick (e.g. the video writer)
  // When set, the episode's Controller runs this policy instead of the configured controller's
  // (e.g. a learner mixed with the expert); the same limits, 1 kHz filter, success rule and
  // starts apply. Under ControllerKind::Policy gamma and e_w still read the model's own output.
  PolicyFactory make_policy{};
};

// The policy's model for an evaluation, read once from config.model: nn::load_model, and for a
// file that does not record its setup, nn::ModelSetup's documented defaults filled in with a
// warning (core/warning.hpp). nullptr for the baselines. Throws FileError, FormatError.
std::shared_ptr<const nn::Model> load_policy_model(const EvalConfig& config);

class EpisodeRunner {
 public:
  // Validates `config`, builds the sampler and the world. `model`: the policy's model read once
  // (load_policy_model), required for ControllerKind::Policy, ignored otherwise. Each episode
  // makes its Controller from it (Controller::from_model, one per object width as an
  // integrator makes them) and reads the network's own output at the end for gamma and e_w.
  // The model's setup decides what config leaves open: the FOV (fov_deg 0), the gripper
  // opening and the target disc (see sampling_config). A model without a recorded setup gets
  // nn::ModelSetup's defaults, with a warning. Throws ConfigError, FileError, FormatError.
  EpisodeRunner(const EvalConfig& config, const sim::RobotDescription& robot,
                std::shared_ptr<const nn::Model> model = nullptr);
  ~EpisodeRunner();
  EpisodeRunner(EpisodeRunner&&) noexcept;
  EpisodeRunner& operator=(EpisodeRunner&&) noexcept;

  // Runs episode `index`. Never throws for what happens in the loop (that is the outcome);
  // throws Error if the sampler finds no start (a configuration that cannot work), FileError or
  // FormatError if the model cannot be loaded.
  EpisodeResult run(std::uint64_t index, const EpisodeOptions& options = {});

  // The configuration in use (fov_deg resolved, see resolve_fov).
  const EvalConfig& config() const;
  // The iconic input the controllers take (size, channels).
  vision::IconicConfig input() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::eval
