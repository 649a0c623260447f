#pragma once
// Tiny datasets and networks for the trainer tests: a few demos of 64x64 images of a disc whose
// position and size set the labels (so there is something to learn), and a network small enough
// that a step takes milliseconds.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/dataset/writer.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/train/trainer_config.hpp"

namespace seegrasp::train::testing {

struct TinyDataset {
  int side = 64;
  int channels = 1;
  int demos = 6;
  int samples = 7;         // demo i has samples + i % 3
  bool distinct_last_target = false;  // the last demo gets another target image
  // What a dataset of the generator records about its setup (docs/dataset.md); "{}" for none.
  std::string env_args = R"({"test": "tiny", "gripper_max_width_m": 0.08,
    "world": {"camera": {"fov_deg": 70}, "target": {"radius_fraction": 0.25}}})";
};

inline void draw(std::uint8_t* out, int side, int channels, double cx, double cy, double r) {
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x) {
      const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy) - r;
      const double a = std::fmin(1.0, std::fmax(0.0, 0.5 - d));
      for (int c = 0; c < channels; ++c) {
        out[(std::size_t(y) * side + x) * channels + c] =
            static_cast<std::uint8_t>(std::lround(a * (255 - 30 * c)));
      }
    }
  }
}

inline void write_tiny_dataset(const std::filesystem::path& path, const TinyDataset& t = {}) {
  dataset::WriterConfig config;
  config.image = {t.side, t.side, t.channels};
  config.action_min = {-0.2, -0.2, -0.3, 0.0};
  config.action_max = {0.2, 0.2, 0.3, 0.08};
  config.env_args = t.env_args;
  config.valid_fraction = 0.34;
  config.split_seed = 3;
  dataset::Writer writer(path, config);
  const std::size_t bytes = config.image.bytes();
  for (int i = 0; i < t.demos; ++i) {
    dataset::Demo d;
    d.num_samples = std::size_t(t.samples + i % 3);
    d.ball_radius = 0.03;
    d.target_image.resize(bytes);
    const bool other = t.distinct_last_target && i == t.demos - 1;
    draw(d.target_image.data(), t.side, t.channels, t.side / 2.0, t.side / 2.0,
         t.side / (other ? 5.0 : 4.0));
    d.current_images.resize(d.num_samples * bytes);
    Rng rng = Rng::for_item(77, std::uint64_t(i));
    for (std::size_t n = 0; n < d.num_samples; ++n) {
      const double u = rng.uniform(), v = rng.uniform(), s = rng.uniform();
      draw(d.current_images.data() + n * bytes, t.side, t.channels, t.side * (0.2 + 0.6 * u),
           t.side * (0.2 + 0.6 * v), 3.0 + s * t.side / 5.0);
      d.actions.insert(d.actions.end(), {float(u), float(v), float(s), float(1.0 - s)});
      for (int k = 0; k < 7; ++k) d.states.joint_positions.push_back(0.1 * k);
      for (int k = 0; k < 7; ++k) d.states.tcp_pose.push_back(k == 6 ? 1.0 : 0.0);
      for (int k = 0; k < 7; ++k) d.states.camera_pose.push_back(k == 6 ? 1.0 : 0.0);
      for (int k = 0; k < 3; ++k) d.states.ball_position.push_back(0.0);
      for (int k = 0; k < 4; ++k) d.states.command.push_back(0.0);
      d.states.time.push_back(0.04 * double(n));
    }
    writer.add_demo(std::size_t(i), std::move(d));
  }
  writer.finish();
}

// A network of a few tens of thousands of weights: width x0.125, one hidden layer of 16.
inline nn::Architecture tiny_architecture(int side = 64,
                                          nn::PixelFormat format = nn::PixelFormat::Gray) {
  return nn::Architecture{.input_size = side,
                          .pixel_format = format,
                          .width_multiplier = 0.125,
                          .head_hidden = {16},
                          .dropout = 0.0};
}

inline void write_tiny_model(const std::filesystem::path& path,
                             const nn::Architecture& a = tiny_architecture(),
                             std::uint64_t seed = 5) {
  nn::save_model(nn::Model::random(a, seed), path);
}

// A trainer config on `dataset` starting from `init`, quiet and small.
inline TrainerConfig tiny_config(const std::filesystem::path& dataset,
                                 const std::filesystem::path& init,
                                 const std::filesystem::path& run) {
  TrainerConfig c;
  c.dataset = dataset;
  c.init = init;
  c.run_dir = run;
  c.learning_rate = 1e-3;
  c.batch_size = 4;
  c.epochs = 2;
  c.lr_step_epochs = 1;
  c.checkpoint_every_steps = 3;
  c.log_every_steps = 1;
  c.threads = 1;
  // Float32 products: these tests compare with float32 arithmetic (PyTorch, sums of batch
  // slices, resumed runs); bf16 runs have tests of their own.
  c.precision = nn::TrainingPrecision::F32;
  return c;
}

inline std::string bytes_of(const std::filesystem::path& path) {
  return read_file(path, std::uintmax_t{1} << 30);
}

// A fresh folder, removed with everything in it at the end of the test.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static int counter = 0;
    path_ = std::filesystem::temp_directory_path() /
            ("seegrasp-train-" + tag + "-" + std::to_string(::getpid()) + "-" +
             std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace seegrasp::train::testing
