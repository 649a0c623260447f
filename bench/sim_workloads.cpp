#include "sim_workloads.hpp"

#include <cmath>

#include "seegrasp/sim/panda.hpp"

namespace seegrasp::bench {

namespace {

sim::SceneConfig scene_ahead_of_the_camera(double ball_radius) {
  const sim::World probe(panda_description());
  sim::SceneConfig scene;
  scene.object = sim::ObjectShape::sphere(ball_radius);
  scene.path = sim::ObjectPath::fixed(probe.base_T_camera() * Eigen::Vector3d(0.02, -0.01, 0.25));
  return scene;
}

}  // namespace

const sim::RobotDescription& panda_description() {
  static const sim::RobotDescription d = sim::panda::load();
  return d;
}

SimTick::SimTick(int iconic_channels, double ball_radius)
    : world_(panda_description(), {}, scene_ahead_of_the_camera(ball_radius)),
      iconic_config_{.size = 224, .channels = iconic_channels} {}

Eigen::Vector3d circling_velocity(long k) {
  const double a = 0.1 * static_cast<double>(k);
  return {0.08 * std::cos(a), 0.08 * std::sin(a), 0.02 * std::sin(0.3 * a)};
}

vision::Detection SimTick::tick() {
  world_.step(circling_velocity(k_++));
  world_.render_object_mask(mask_);
  return vision::render_iconic_from_mask(mask_, iconic_config_, iconic_);
}

}  // namespace seegrasp::bench
