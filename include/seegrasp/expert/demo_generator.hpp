#pragma once
// One demonstration at a time: the scripted expert drives the simulated Panda from a start point
// on the rings to the grasp pose, and every control tick (25 Hz) is recorded as a sample.
//
// One tick k (docs/expert.md):
//   1. the camera's view now -- after the arm moved during tick k-1 -- is rendered (ball mask,
//      detection noise) and made into the iconic image by seegrasp::vision;
//   2. the label comes from the ground truth: where the camera sits at its grasp pose (the goal)
//      in the camera frame, camera_p_goal = camera_p_ball - D z (D = World::grasp_distance),
//      fed to the expert field (or to the paper-literal spline, by time);
//   3. image, label and states (joints, TCP and camera pose, ball, command in physical units, time)
//      are appended to the demonstration;
//   4. the command is sent: the fingers follow the width, World::step(velocity) moves the arm
//      through the simulator's Cartesian velocity controller for one tick.
// So sample k's image is what the camera saw after the step of tick k-1, and its label is the
// command the expert sent from there.
//
// Reproducibility: demonstration `index` of stream `seed` uses Rng::for_item(seed, index) for
// everything random, and the world is reset for every demonstration, so its bytes depend on
// (config, seed, index) only: not on the thread that made it, nor on what that thread made before
// (a test checks both).
//
// Threading: a DemoGenerator owns its World: use one per thread.
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>

#include "seegrasp/dataset/demo.hpp"
#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/sim/robot_description.hpp"
#include "seegrasp/sim/world.hpp"

namespace seegrasp::expert {

// What was drawn for a demonstration.
struct DemoStart {
  sim::ObjectShape object;                                  // the shape and its size
  double size = 0.0;  // m, the size drawn in [radius_min, radius_max] (a sphere's radius)
  Eigen::Matrix3d base_R_object = Eigen::Matrix3d::Identity();  // its orientation
  // m: the sphere's radius; for another shape the radius of the sphere with the same grasp
  // distance (object_sampling.hpp: what the expert's field is scaled by).
  double ball_radius = 0.0;
  double grasp_distance = 0.0;  // m, camera to object centre at the goal
  // The target disc of this demonstration (GeneratorConfig::target_for) and, with a bracket, the
  // object's size class (-1 without).
  vision::TargetImageConfig target{};
  int size_class = -1;
  double camera_reach = 0.0;    // m, the camera mount: the bracket, or grasp_distance without one
  double fov_deg = 0.0;         // deg, the camera's FOV in this demonstration
  double object_width = 0.0;    // m, w_s: the object's width across the fingers at the goal
  Eigen::Vector3d base_p_ball = Eigen::Vector3d::Zero();   // m, the object's centre
  bool recovery = false;       // a recovery start (RecoveryStartsConfig), not on a ring
  int ring = 0;                // index into StartRingsConfig::radii; -1 for a recovery start
  double ring_radius = 0.0;    // m, after jitter
  double angle = 0.0;          // rad, around the approach axis from the camera's x axis
  double height = 0.0;         // m, back along the approach axis (negative: past the goal)
  Eigen::Isometry3d base_T_camera = Eigen::Isometry3d::Identity();  // the camera at the start
  // m, where the camera sits at the grasp pose ("goal"), in the start camera frame
  Eigen::Vector3d camera_p_goal = Eigen::Vector3d::Zero();
  int attempts = 1;            // draws until the start was in view and reachable
};

struct DemoResult {
  dataset::Demo demo;  // ready for dataset::Writer::add_demo
  DemoStart start;
  // Consistent mode: the goal was held for goal_ticks samples; paper-literal: the duration ran out.
  bool converged = false;
  double final_error = 0.0;    // m, |camera_p_goal| at the last sample
  int clipped_labels = 0;      // velocity components cut to +-velocity_limit (paper-literal only)
  int noisy_frames = 0;        // frames with any detection noise
  int undetected_frames = 0;   // frames whose iconic image is black (no detection)
};

class DemoGenerator {
 public:
  // Validates `config`, builds the world (copies `robot`) and renders the target image. Throws
  // ConfigError for a bad config.
  DemoGenerator(const GeneratorConfig& config, const sim::RobotDescription& robot);
  // The same with the Panda of sim::panda::load() (throws FileError/FormatError if it fails).
  explicit DemoGenerator(const GeneratorConfig& config);
  ~DemoGenerator();
  DemoGenerator(DemoGenerator&&) noexcept;
  DemoGenerator& operator=(DemoGenerator&&) noexcept;

  // Demonstration `index` of stream `seed`. Throws Error if no start point was in view and
  // reachable within max_start_attempts draws (a configuration that cannot work).
  DemoResult generate(std::uint64_t seed, std::uint64_t index);

  // Only the start of demonstration `index` (the first draws of generate(), no rollout).
  DemoStart sample_start(std::uint64_t seed, std::uint64_t index);

  const GeneratorConfig& config() const;
  dataset::ImageFormat image_format() const;
  // The fixed target image (image.size^2, CV_8UC(channels)).
  const cv::Mat& target_image() const;
  // The world, as the last demonstration left it (for tests and tools).
  const sim::World& world() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// [x, y, z, qx, qy, qz, qw] of a pose (the dataset's convention), with qw >= 0.
std::array<double, 7> pose_to_array(const Eigen::Isometry3d& pose);

}  // namespace seegrasp::expert
