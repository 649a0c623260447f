#pragma once
// Shared pieces of the DAgger tests: a small expert dataset (64 px gray, exact detections), a
// random network of a few thousand weights that speaks its labels.
#include <filesystem>
#include <string>

#include "../train/train_fixture.hpp"
#include "seegrasp/dagger/dagger_config.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/expert/dataset_generation.hpp"
#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::dagger::testing {

// Scratch folders and whole-file reads: the trainer tests' own.
using train::testing::bytes_of;
using train::testing::TempDir;

inline expert::GeneratorConfig small_generator() {
  expert::GeneratorConfig g;
  g.image = {.size = 64, .channels = 1};
  g.world.camera.resolution = 64;
  g.noise = vision::DetectionNoiseConfig::none();
  return g;
}

// About 150 pairs of expert demonstrations (seed 0), one thread.
inline void write_small_dataset(const std::filesystem::path& path) {
  expert::GenerationOptions options;
  options.pairs = 150;
  options.threads = 1;
  options.valid_fraction = 0.25;
  expert::generate_dataset(path, small_generator(), options);
}

// A random network (width x0.125, one hidden layer of 16) with the dataset's label ranges and
// setup.
inline void write_small_model(const std::filesystem::path& path,
                              const std::filesystem::path& dataset, std::uint64_t seed = 5) {
  const dataset::Reader reader(dataset);
  nn::Model m = nn::Model::random(nn::Architecture{.input_size = 64,
                                                   .pixel_format = nn::PixelFormat::Gray,
                                                   .width_multiplier = 0.125,
                                                   .head_hidden = {16},
                                                   .dropout = 0.0},
                                  seed);
  m.label_normalization = nn::LabelNormalization{reader.action_min(), reader.action_max()};
  // What seegrasp train records from the dataset's env_args (the generator's opening and FOV).
  nn::ModelSetup setup;
  setup.gripper_max_width = small_generator().gripper_max_width;
  setup.camera_fov_deg_min = setup.camera_fov_deg_max = small_generator().world.camera.fov_deg;
  m.setup = setup;
  nn::save_model(m, path);
}

// One small round: 4 one-second rollouts (static, a ball moving on lines at 40 mm/s) of at most
// 12 recorded samples each, one epoch
// of batch 8, 2 held-out static episodes. One thread.
inline DaggerConfig small_config(const std::filesystem::path& model,
                                 const std::filesystem::path& dataset,
                                 const std::filesystem::path& run) {
  DaggerConfig c;
  c.model = model;
  c.dataset = dataset;
  c.run_dir = run;
  c.rounds = 1;
  c.episodes_per_round = 4;
  c.beta = 0.5;
  c.seed = 3;
  c.rollouts = parse_scenario_list("static,dynamic:0.04", "test");
  c.episode.motion = eval::Motion::Line;
  c.evaluation = parse_scenario_list("static", "test");
  c.eval_episodes = 2;
  c.max_time_s = 1.0;
  c.max_samples_per_episode = 12;  // 1 s = 25 ticks: long rollouts are thinned
  c.retrain = {
      .epochs = 1, .learning_rate = 1e-3, .lr_step_epochs = 1, .lr_gamma = 0.5, .batch_size = 8};
  c.threads = 1;
  return c;
}

}  // namespace seegrasp::dagger::testing
