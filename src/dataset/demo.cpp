#include "seegrasp/dataset/demo.hpp"

#include <cmath>
#include <sstream>

#include "seegrasp/core/error.hpp"

namespace seegrasp::dataset {
namespace {

void expect_size(std::string_view where, std::string_view field, std::size_t found,
                 std::size_t expected, std::string_view rule) {
  if (found == expected) return;
  std::ostringstream out;
  out << where << "." << field << " has " << found << " values, expected " << expected << " ("
      << rule << ")";
  throw ConfigError(out.str());
}

template <typename T>
void expect_finite(std::string_view where, std::string_view field, const std::vector<T>& values,
                   std::size_t width) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      std::ostringstream out;
      out << where << "." << field << "[" << i / width << "][" << i % width << "] = " << values[i]
          << ": expected a finite number";
      throw ConfigError(out.str());
    }
  }
}

// "<prefix><field>[row][column] = v: expected a finite number" for the first non-finite value.
std::string first_non_finite(std::string_view prefix, std::string_view field,
                             const std::vector<double>& values, std::size_t width) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      std::ostringstream out;
      out << prefix << field << "[" << i / width << "][" << i % width << "] = " << values[i]
          << ": expected a finite number";
      return out.str();
    }
  }
  return {};
}

}  // namespace

std::string DemoStates::first_problem(std::string_view prefix) const {
  for (std::string problem :
       {first_non_finite(prefix, "joint_positions", joint_positions, kJointDim),
        first_non_finite(prefix, "tcp_pose", tcp_pose, kPoseDim),
        first_non_finite(prefix, "camera_pose", camera_pose, kPoseDim),
        first_non_finite(prefix, "ball_position", ball_position, kBallPositionDim),
        first_non_finite(prefix, "command", command, kCommandDim),
        first_non_finite(prefix, "time", time, 1)}) {
    if (!problem.empty()) return problem;
  }
  for (std::size_t i = 1; i < time.size(); ++i) {
    if (time[i] < time[i - 1]) {
      std::ostringstream out;
      out << prefix << "time decreases at sample " << i << " (" << time[i - 1] << " s, then "
          << time[i] << " s)";
      return out.str();
    }
  }
  return {};
}

void Demo::validate(const ImageFormat& image, std::string_view where) const {
  if (num_samples == 0) throw ConfigError(std::string(where) + ".num_samples = 0: expected >= 1");
  if (!(std::isfinite(ball_radius) && ball_radius > 0)) {
    std::ostringstream out;
    out << where << ".ball_radius = " << ball_radius << ": expected a finite radius > 0 (m)";
    throw ConfigError(out.str());
  }
  const std::size_t n = num_samples;
  expect_size(where, "current_images", current_images.size(), n * image.bytes(),
              "num_samples x H x W x C");
  expect_size(where, "target_image", target_image.size(), image.bytes(), "H x W x C");
  expect_size(where, "actions", actions.size(), n * kActionDim, "num_samples x 4");
  expect_size(where, "states.joint_positions", states.joint_positions.size(), n * kJointDim,
              "num_samples x 7");
  expect_size(where, "states.tcp_pose", states.tcp_pose.size(), n * kPoseDim, "num_samples x 7");
  expect_size(where, "states.camera_pose", states.camera_pose.size(), n * kPoseDim,
              "num_samples x 7");
  expect_size(where, "states.ball_position", states.ball_position.size(), n * kBallPositionDim,
              "num_samples x 3");
  expect_size(where, "states.command", states.command.size(), n * kCommandDim, "num_samples x 4");
  expect_size(where, "states.time", states.time.size(), n, "num_samples");

  if (!yaw_actions.empty()) {
    expect_size(where, "yaw_actions", yaw_actions.size(), n, "num_samples (or none)");
    for (std::size_t i = 0; i < yaw_actions.size(); ++i) {
      if (!(yaw_actions[i] >= 0.0f && yaw_actions[i] <= 1.0f)) {
        std::ostringstream out;
        out << where << ".yaw_actions[" << i << "] = " << yaw_actions[i]
            << ": expected a normalised label in [0, 1]";
        throw ConfigError(out.str());
      }
    }
  }
  expect_finite(where, "actions", actions, kActionDim);
  for (std::size_t i = 0; i < actions.size(); ++i) {
    if (!(actions[i] >= 0.0f && actions[i] <= 1.0f)) {
      std::ostringstream out;
      out << where << ".actions[" << i / kActionDim << "][" << i % kActionDim
          << "] = " << actions[i] << ": expected a normalised label in [0, 1]";
      throw ConfigError(out.str());
    }
  }
  const std::string problem = states.first_problem("states.");
  if (!problem.empty()) throw ConfigError(std::string(where) + "." + problem);
}

}  // namespace seegrasp::dataset
