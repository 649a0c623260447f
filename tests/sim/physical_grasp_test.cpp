// The physical Franka Hand in Bullet: force-limited grasps of rigid objects that rest on the
// table, a lift, and a hold during which the object must neither creep nor jitter.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/inverse_kinematics.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/world.hpp"

namespace seegrasp::sim {
namespace {

const RobotDescription& panda_description() {
  static const RobotDescription d = panda::load();
  return d;
}

// A physical world with `shape` resting on the table at (0.45, 0.05) and the hand above it,
// looking down, its pads' centre (the TCP) `above` m over the object's centre, fingers open.
struct Rig {
  World world;
  Eigen::Matrix3d base_R_camera = camera_rotation_looking_along({0, 0, -1}, {0, -1, 0});

  Rig(const ObjectShape& shape, const ObjectMaterial& material, double above,
      SupportConfig support = {}, ObjectPath path = ObjectPath::fixed({0, 0, 0}),
      std::vector<Neighbour> neighbours = {})
      : world(panda_description(), config()) {
    SceneConfig scene;
    scene.neighbours = std::move(neighbours);
    scene.object = shape;
    scene.material = material;
    scene.support = support;
    const Eigen::Vector3d centre =
        scene.table.ball_resting_at(0.45, 0.05, shape.support(-Eigen::Vector3d::UnitZ()));
    if (path.kind() == ObjectPath::Kind::Fixed) {
      scene.path = ObjectPath::fixed(centre);
    } else {
      scene.path = path;
    }
    world.set_scene(scene);
    world.set_held_orientation(base_R_camera);
    const double reach = world.grasp_distance();
    world.set_camera_reach(reach);
    const Eigen::Vector3d start = scene.path.position(0.0);
    const Eigen::Isometry3d camera =
        camera_pose_looking_along(start + Eigen::Vector3d(0, 0, reach + above), {0, 0, -1},
                                  {0, -1, 0});
    KinematicState ws = world.kinematics().make_state();
    const IkResult ik = solve_ik(world.kinematics(), world.camera_link(), camera,
                                 panda::start_configuration(), {}, &ws);
    EXPECT_TRUE(ik.success);
    world.set_finger_width(0.08);
    world.reset(ik.q, 0.0);
    world.set_held_orientation(base_R_camera);
  }

  static WorldConfig config() {
    WorldConfig c;
    c.gripper = WorldConfig::Gripper::Physical;
    c.camera = {.fov_deg = 70, .resolution = 64};
    return c;
  }

  // Physics steps at a base-frame camera velocity for `seconds`.
  void run(const Eigen::Vector3d& velocity, double seconds) {
    const int steps = static_cast<int>(std::lround(seconds * world.config().physics_rate_hz));
    for (int i = 0; i < steps; ++i) world.substep(velocity, World::Frame::Base);
  }

  // Lifts by `height` at `speed` with short acceleration ramps (0.5 m/s^2).
  void lift(double height, double speed) {
    const double dt = 1.0 / world.config().physics_rate_hz;
    const double ramp = speed / 0.5;
    const double cruise = height / speed - ramp;
    for (double t = 0; t < cruise + 2 * ramp; t += dt) {
      const double v = t < ramp ? speed * t / ramp
                       : t > cruise + ramp ? speed * std::max(0.0, cruise + 2 * ramp - t) / ramp
                                           : speed;
      world.substep({0, 0, v}, World::Frame::Base);
    }
  }

  Eigen::Vector3d object_in_tcp() const {
    return world.base_T_tcp().inverse() * world.base_p_object();
  }
};

struct Shape {
  const char* name;
  ObjectShape shape;
};

class PhysicalHold : public ::testing::TestWithParam<Shape> {};

TEST_P(PhysicalHold, GraspedObjectSurvivesALiftAndAFiveSecondHold) {
  const ObjectShape shape = GetParam().shape;
  // The heaviest and most slippery object the episodes draw, at a moderate grasp force.
  Rig rig(shape, {.mass = 0.4, .friction = 0.5}, 0.0);
  World& w = rig.world;
  const double rest_z = w.base_p_object().z();
  rig.run(Eigen::Vector3d::Zero(), 0.2);  // settle on the table
  EXPECT_NEAR(w.base_p_object().z(), rest_z, 2e-4) << "the object sank or jumped while resting";
  const double width = 2.0 * shape.support(Eigen::Vector3d::UnitY());
  w.grasp(width, 0.1, 20.0);
  int steps = 0;
  while (!w.gripper().stopped && steps < 250) {
    w.substep(Eigen::Vector3d::Zero(), World::Frame::Base);
    ++steps;
  }
  ASSERT_TRUE(w.gripper().stopped);
  EXPECT_TRUE(w.gripper().grasped) << "stopped at " << w.gripper().width << " m";
  EXPECT_NEAR(w.gripper().width, width, 1.5e-3);
  rig.run(Eigen::Vector3d::Zero(), 0.2);
  EXPECT_NEAR(w.contacts().left_pad_force, 20.0, 1.0);
  EXPECT_NEAR(w.contacts().right_pad_force, 20.0, 1.0);

  rig.lift(0.10, 0.05);
  EXPECT_NEAR(w.base_p_object().z() - rest_z, 0.10, 0.005);
  // The hold: 5 s with the arm still. The object must stay put in the hand.
  const Eigen::Vector3d start = rig.object_in_tcp();
  double worst = 0.0;
  for (int i = 0; i < 5 * 250; ++i) {
    w.substep(Eigen::Vector3d::Zero(), World::Frame::Base);
    worst = std::max(worst, (rig.object_in_tcp() - start).norm());
  }
  std::printf("%s: grasp after %d steps at %.4f m, pads %.2f / %.2f N, held drift %.3f mm\n",
              GetParam().name, steps, w.gripper().width, w.contacts().left_pad_force,
              w.contacts().right_pad_force, 1e3 * worst);
  EXPECT_LE(worst, 1e-3) << "the held object crept or jittered";
  EXPECT_GT(w.contacts().grasp_force(), 15.0);
}

INSTANTIATE_TEST_SUITE_P(Shapes, PhysicalHold,
                         ::testing::Values(Shape{"sphere", ObjectShape::sphere(0.03)},
                                           Shape{"apple", ObjectShape::apple(0.033, 0.03, 0.027)},
                                           Shape{"cylinder", ObjectShape::cylinder(0.03, 0.09)},
                                           Shape{"box", ObjectShape::box({0.025, 0.02, 0.03})}),
                         [](const auto& info) { return std::string(info.param.name); });

// A can standing on the table `along` m from the object's centre (base frame offset), at rest.
Neighbour can_beside(const Eigen::Vector3d& along, double height) {
  Neighbour n;
  n.shape = ObjectShape::cylinder(0.03, height);
  n.material = {.mass = 0.2, .friction = 0.6};
  n.base_T_neighbour.translation() =
      Eigen::Vector3d(0.45, 0.05, 0.0) + along + Eigen::Vector3d(0, 0, height / 2);
  return n;
}

TEST(Neighbours, RestOnTheTableUntilTouched) {
  Rig rig(ObjectShape::sphere(0.03), {}, 0.0, {}, ObjectPath::fixed({0, 0, 0}),
          {can_beside({0.09, 0, 0}, 0.08), can_beside({0, 0.1, 0}, 0.06)});
  World& w = rig.world;
  const std::vector<Eigen::Isometry3d> start = w.base_T_neighbours();
  ASSERT_EQ(start.size(), 2u);
  rig.run(Eigen::Vector3d::Zero(), 1.0);
  const std::vector<Eigen::Isometry3d> now = w.base_T_neighbours();
  for (std::size_t i = 0; i < start.size(); ++i) {
    EXPECT_LT((now[i].translation() - start[i].translation()).norm(), 5e-4)
        << "neighbour " << i << " sank, slid or jumped at rest";
  }
  EXPECT_EQ(w.contacts().robot_neighbour_force, 0.0);
}

TEST(Neighbours, TheHandPushesOneItRunsInto) {
  // The pads 10 cm above the ball; a tall can 9 cm beside it in the hand's path.
  Rig rig(ObjectShape::sphere(0.03), {}, 0.10, {}, ObjectPath::fixed({0, 0, 0}),
          {can_beside({0.09, 0, 0}, 0.2)});
  World& w = rig.world;
  const Eigen::Vector3d start = w.base_T_neighbours().at(0).translation();
  double force = 0.0;
  for (int i = 0; i < 2 * 250; ++i) {
    w.substep(Eigen::Vector3d(0.05, 0, 0), World::Frame::Base);
    force = std::max(force, w.contacts().robot_neighbour_force);
  }
  const double moved = (w.base_T_neighbours().at(0).translation() - start).norm();
  std::printf("can pushed %.1f mm, largest hand-neighbour force %.1f N\n", 1e3 * moved, force);
  EXPECT_GT(moved, 0.01);
  EXPECT_GT(force, 0.5);  // sliding a 0.2 kg can at friction 0.6 takes 1.2 N
}

}  // namespace
}  // namespace seegrasp::sim
