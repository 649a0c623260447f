#pragma once
// The simulator's workloads, measured by sim_benchmark (BM_ControlTick) and by the "sim" section
// of `seegrasp bench`.
#include <opencv2/core.hpp>

#include "seegrasp/sim/robot_description.hpp"
#include "seegrasp/sim/world.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::bench {

// The Panda, loaded once per process.
const sim::RobotDescription& panda_description();

// Tool velocity (m/s) for tick k that circles, so the arm stays near its start however long the
// run.
Eigen::Vector3d circling_velocity(long k);

// One 25 Hz control tick as the expert and the evaluation pay it: World::step (10 physics
// substeps, each with forward kinematics and the Cartesian DLS controller), the camera's object
// mask and the iconic image at 224 px. The ball sits 0.25 m ahead of the camera at the start
// pose; the commanded velocity circles, so the arm stays near its start however long the run.
class SimTick {
 public:
  SimTick(int iconic_channels, double ball_radius);
  vision::Detection tick();

 private:
  sim::World world_;
  vision::IconicConfig iconic_config_;
  cv::Mat mask_, iconic_;
  long k_ = 0;
};

}  // namespace seegrasp::bench
