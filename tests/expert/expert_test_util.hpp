#pragma once
// Shared helpers of the expert tests: small, fast generator configurations, the Panda loaded once,
// scratch paths, and the relative pose recomputed from a sample's recorded states (independently
// of the generator's own code path).
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <string>

#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/robot_description.hpp"

namespace seegrasp::expert::test {

inline const sim::RobotDescription& panda() {
  static const sim::RobotDescription robot = sim::panda::load();
  return robot;
}

// 64 px gray, exact detections: what the geometry tests need, and fast.
inline GeneratorConfig small_config() {
  GeneratorConfig c;
  c.image = {.size = 64, .channels = 1};
  c.world.camera.resolution = 64;
  c.noise = vision::DetectionNoiseConfig::none();
  c.recovery.fraction = 0.0;  // ring starts only; the recovery tests turn them on
  return c;
}

// Every start straight above the grasp position at a random height: all demonstrations travel the
// same line, so samples of different demonstrations share relative poses all along the approach
// (not only at the goal), which is what the label-invariant test needs.
inline GeneratorConfig vertical_config() {
  GeneratorConfig c = small_config();
  c.rings.radii = {0.0};
  c.rings.angles = 1;
  c.rings.angle_jitter = 0.0;
  c.rings.radius_jitter = 0.0;
  c.rings.height_min = 0.05;
  c.rings.height_max = 0.30;
  return c;
}

// A scratch file name unique to this process and test.
inline std::filesystem::path scratch_path(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("seegrasp_expert_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

inline void remove_scratch() {
  std::error_code ec;
  std::filesystem::remove_all(std::filesystem::temp_directory_path() /
                                  ("seegrasp_expert_test_" + std::to_string(::getpid())),
                              ec);
}

// [x, y, z, qx, qy, qz, qw] -> pose.
inline Eigen::Isometry3d pose_from(const double* p) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond(p[6], p[3], p[4], p[5]).normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return pose;
}

// Where the camera sits at its grasp pose (the goal), in the camera frame (m), for a recorded
// sample: its states/camera_pose row (base_T_camera) and states/ball_position row (base_p_ball).
inline Eigen::Vector3d camera_p_goal_from_states(const GeneratorConfig& c,
                                                 const double* base_T_camera,
                                                 const double* base_p_ball, double radius) {
  const Eigen::Vector3d ball(base_p_ball[0], base_p_ball[1], base_p_ball[2]);
  const Eigen::Vector3d camera_p_ball = pose_from(base_T_camera).inverse() * ball;
  const double d = sim::grasp_distance(radius, c.world.camera.fov_deg, c.world.target);
  return camera_p_ball - d * Eigen::Vector3d::UnitZ();
}

}  // namespace seegrasp::expert::test
