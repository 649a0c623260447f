#pragma once
// One demonstration as the expert produces it and the writer stores it: N samples, each an image
// the camera saw, the normalised label, and the robot and scene state at that tick.
//
// All arrays are flat, row-major, sample after sample (index [n * width + k]); their lengths must
// agree with `num_samples` (Writer::add_demo checks and says which field is wrong).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/dataset/layout.hpp"

namespace seegrasp::dataset {

// Per-sample state of the robot and scene, N rows each. Stored under /data/demo_<i>/states.
struct DemoStates {
  std::vector<double> joint_positions;  // N × 7, rad, Panda joints 1..7
  std::vector<double> tcp_pose;         // N × 7, base frame, [x, y, z (m), qx, qy, qz, qw]
  std::vector<double> camera_pose;      // N × 7, base frame, [x, y, z (m), qx, qy, qz, qw]
  std::vector<double> ball_position;    // N × 3, base frame, m
  std::vector<double> command;          // N × 4, [vx, vy, vz] m/s camera frame, width m
  std::vector<double> time;             // N, s since the start of the demonstration

  // The first value that no demonstration can hold, described for a message whose fields are
  // prefixed with `prefix` ("states." or "states/"): "tcp_pose[1][2] = nan: expected a finite
  // number", "time decreases at sample 5 (0.2 s, then 0.16 s)"; empty if there is none. The
  // writer (Demo::validate) and the reader refuse the same states with it.
  std::string first_problem(std::string_view prefix) const;
};

struct Demo {
  std::size_t num_samples = 0;  // N >= 1
  double ball_radius = 0.0;     // m, > 0

  // N × H × W × C bytes: sample n's image at [n * H*W*C], row-major HWC, RGB for C = 3.
  std::vector<std::uint8_t> current_images;
  // H × W × C bytes, the same format.
  std::vector<std::uint8_t> target_image;
  // N × 4, [vx, vy, vz, width] normalised to [0, 1] by the dataset's action_min/action_max.
  std::vector<float> actions;
  // N yaw-rate labels normalised to [0, 1] by the dataset's yaw_rate_limit, or empty in a dataset
  // without yaw (layout.hpp).
  std::vector<float> yaw_actions;

  DemoStates states;

  // Throws ConfigError naming `where` and the field if an array's length disagrees with
  // num_samples and `image`, or if a value is NaN/inf, or an action lies outside [0, 1], or
  // num_samples or ball_radius is out of range.
  void validate(const ImageFormat& image, std::string_view where = "Demo") const;
};

}  // namespace seegrasp::dataset
