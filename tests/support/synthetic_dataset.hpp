#pragma once
// Small synthetic datasets for the dataset and report tests: every value depends on (demo, sample,
// element) only, so a test can recompute what it expects to read back.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/dataset/demo.hpp"
#include "seegrasp/dataset/writer.hpp"

namespace seegrasp::dataset::testing {

inline WriterConfig small_config(int size, int channels) {
  WriterConfig config;
  config.image = {size, size, channels};
  config.action_min = {-0.2, -0.2, -0.3, 0.0};
  config.action_max = {0.2, 0.2, 0.3, 0.08};
  config.env_args = R"({"preset": "test", "seed": 7, "image_size": )" + std::to_string(size) + "}";
  config.valid_fraction = 0.2;
  config.split_seed = 11;
  return config;
}

// An iconic image (a white anti-aliased disc on black) whose centre and radius move with the
// sample, plus a few noisy pixels so that corrupting a chunk changes something detectable.
inline void draw_disc(std::uint8_t* out, const ImageFormat& f, double cx, double cy, double r,
                      std::uint64_t noise_seed) {
  Rng rng(noise_seed);
  for (int y = 0; y < f.height; ++y) {
    for (int x = 0; x < f.width; ++x) {
      const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy) - r;
      const double a = std::clamp(0.5 - d, 0.0, 1.0);
      for (int c = 0; c < f.channels; ++c) {
        auto v = static_cast<int>(std::lround(a * (255 - 20 * c)));
        if (rng.below(16) == 0) v = static_cast<int>(rng.below(256));
        out[(static_cast<std::size_t>(y) * f.width + x) * f.channels + c] =
            static_cast<std::uint8_t>(v);
      }
    }
  }
}

inline Demo make_demo(std::size_t index, std::size_t n, const ImageFormat& f) {
  Demo d;
  d.num_samples = n;
  d.ball_radius = 0.02 + 0.001 * static_cast<double>(index);
  d.current_images.resize(n * f.bytes());
  d.target_image.resize(f.bytes());
  draw_disc(d.target_image.data(), f, f.width / 2.0, f.height / 2.0, f.width / 4.0, 1000 + index);
  Rng rng = Rng::for_item(42, index);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(n);
    draw_disc(d.current_images.data() + i * f.bytes(), f, f.width * (0.3 + 0.2 * t),
              f.height * (0.6 - 0.1 * t), 2.0 + t * f.width / 4.0, index * 1000 + i);
    for (std::size_t a = 0; a < kActionDim; ++a) {
      d.actions.push_back(static_cast<float>(rng.uniform()));
    }
    for (std::size_t k = 0; k < kJointDim; ++k)
      d.states.joint_positions.push_back(rng.uniform(-2, 2));
    for (std::size_t k = 0; k < kPoseDim; ++k) d.states.tcp_pose.push_back(rng.uniform(-1, 1));
    for (std::size_t k = 0; k < kPoseDim; ++k) d.states.camera_pose.push_back(rng.uniform(-1, 1));
    for (std::size_t k = 0; k < kBallPositionDim; ++k)
      d.states.ball_position.push_back(rng.uniform(0, 1));
    for (std::size_t k = 0; k < kCommandDim; ++k)
      d.states.command.push_back(rng.uniform(-0.1, 0.1));
    d.states.time.push_back(0.04 * static_cast<double>(i));
  }
  return d;
}

// Demo i has `base + (i % 3)` samples, so demos differ in length.
inline std::size_t demo_length(std::size_t index, std::size_t base) { return base + index % 3; }

inline void write_dataset(const std::filesystem::path& path, const WriterConfig& config,
                          std::size_t demos, std::size_t base_length) {
  Writer writer(path, config);
  for (std::size_t i = 0; i < demos; ++i) {
    writer.add_demo(i, make_demo(i, demo_length(i, base_length), config.image));
  }
  writer.finish();
}

// A fresh folder under the system temp folder, removed by the destructor.
class TempDir {
 public:
  TempDir() {
    path_ =
        std::filesystem::temp_directory_path() /
        ("seegrasp-dataset-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter()++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  static int& counter() {
    static int n = 0;
    return n;
  }
  std::filesystem::path path_;
};

}  // namespace seegrasp::dataset::testing
