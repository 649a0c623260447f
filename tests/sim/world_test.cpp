#include "seegrasp/sim/world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>

#include "allocation_tracker.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/inverse_kinematics.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/vision/iconic.hpp"
#include "seegrasp/vision/target_image.hpp"
#include "sim_test_util.hpp"

namespace seegrasp::sim {
namespace {

const RobotDescription& panda_description() {
  static const RobotDescription d = panda::load();
  return d;
}

// Random interior configurations well away from limits and singularities.
Eigen::VectorXd good_configuration(const World& world, Rng& rng) {
  const Kinematics& kin = world.kinematics();
  KinematicState s = kin.make_state();
  CartesianVelocityController c(kin, world.camera_link());
  for (;;) {
    Eigen::VectorXd q = panda::start_configuration();
    for (int i = 0; i < 7; ++i) q[i] += rng.uniform(-0.5, 0.5);
    if (!kin.within_limits(q, -0.3)) continue;
    kin.forward(q, s);
    if (c.solve(s, Eigen::Vector3d::Zero(), nullptr, 0.04).min_singular_value > 0.1) return q;
  }
}

TEST(World, BulletAgreesWithOurKinematics) {
  World world(panda_description());
  world.set_finger_width(0.05);
  Rng rng(2);
  double worst = 0;
  for (int trial = 0; trial < 10; ++trial) {
    world.reset(good_configuration(world, rng));
    world.step(Eigen::Vector3d(0.05, -0.02, 0.03));
    for (int link = 0; link < 14; ++link) {
      const std::string& name = panda_description().links()[link].name;
      if (name == "panda_link8" || name == "panda_hand_tcp" || name == "panda_camera") continue;
      worst = std::max(worst,
                       (world.bullet_base_T_link(link).matrix() - world.base_T_link(link).matrix())
                           .cwiseAbs()
                           .maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-9);  // every body, fingers (pinned) included
  EXPECT_THROW(world.bullet_base_T_link(world.tcp_link()), ConfigError);  // massless: no body
}

TEST(World, ControlTickIsExactlyTenPhysicsSteps) {
  World world(panda_description());
  EXPECT_DOUBLE_EQ(world.control_period(), 0.04);
  for (int i = 1; i <= 50; ++i) {
    world.step(Eigen::Vector3d::Zero());
    ASSERT_NEAR(world.time(), 0.04 * i, 1e-12);
  }
  EXPECT_EQ(world.ticks(), 50);
}

TEST(World, SubstepsAddUpToATickAndAcceptBaseFrameVelocities) {
  World a(panda_description()), b(panda_description());
  const Eigen::Vector3d v(0.05, -0.03, 0.04);
  a.step(v);
  for (int i = 0; i < 10; ++i) b.substep(v);
  EXPECT_EQ(std::memcmp(a.q().data(), b.q().data(), sizeof(double) * 7), 0);
  EXPECT_EQ(b.physics_steps(), 10);
  EXPECT_EQ(b.ticks(), 0);
  // A base-frame velocity moves the camera along that base-frame direction.
  const Eigen::Vector3d v_base(0.0, 0.1, 0.0);
  const Eigen::Vector3d before = b.base_T_camera().translation();
  for (int i = 0; i < 40; ++i) b.substep(v_base, World::Frame::Base);
  const Eigen::Vector3d moved = (b.base_T_camera().translation() - before) / (40 * 0.004);
  EXPECT_LT((moved - v_base).norm(), 0.01 * v_base.norm());
  EXPECT_THROW(b.substep({std::nan(""), 0, 0}, World::Frame::Base), ConfigError);
}

TEST(World, AYawRateTurnsTheCameraAboutItsOpticalAxisAndNothingElse) {
  World world(panda_description());
  Rng rng(6);
  double worst_rate = 0, worst_axis = 0, worst_drift = 0;
  for (int trial = 0; trial < 10; ++trial) {
    world.reset(good_configuration(world, rng));
    const double yaw = rng.uniform(-0.8, 0.8);
    for (int i = 0; i < 25; ++i) world.substep(Eigen::Vector3d::Zero(), World::Frame::Base, yaw);
    // At speed (after 0.1 s): 0.2 s of turning.
    const Eigen::Isometry3d before = world.base_T_camera();
    for (int i = 0; i < 50; ++i) world.substep(Eigen::Vector3d::Zero(), World::Frame::Base, yaw);
    const Eigen::Isometry3d after = world.base_T_camera();
    const Eigen::Matrix3d turn = before.linear().transpose() * after.linear();  // camera frame
    const double angle = std::atan2(turn(1, 0), turn(0, 0));  // about the camera's z
    worst_rate = std::max(worst_rate, std::abs(angle / 0.2 - yaw));
    worst_axis = std::max(worst_axis, std::acos(std::clamp(
                                          before.linear().col(2).dot(after.linear().col(2)), -1.0, 1.0)));
    worst_drift = std::max(worst_drift, (after.translation() - before.translation()).norm());
  }
  EXPECT_LT(worst_rate, 0.01);    // rad/s
  EXPECT_LT(worst_axis, 1e-3);    // rad: the optical axis keeps its direction
  EXPECT_LT(worst_drift, 5e-4);   // m: the camera turns in place
  World w(panda_description());
  EXPECT_THROW(w.substep(Eigen::Vector3d::Zero(), World::Frame::Base, std::nan("")), ConfigError);
}

TEST(World, TracksTheCommandedToolVelocityWithinTwoPercentOverATick) {
  World world(panda_description());
  Rng rng(4);
  double worst = 0, worst_rotation = 0, worst_from_rest = 0;
  for (int trial = 0; trial < 20; ++trial) {
    world.reset(good_configuration(world, rng));
    Eigen::Vector3d v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    v *= rng.uniform(0.05, 0.25) / v.norm();
    // Tick 0 starts from rest: the torque-limited motors need a few milliseconds to reach the
    // joint speeds, so it is reported, not held to 2%. Ticks 1-3 are at speed.
    for (int tick = 0; tick < 4; ++tick) {
      const Eigen::Isometry3d before = world.base_T_camera();
      const StepReport r = world.step(v);
      ASSERT_DOUBLE_EQ(r.command.scale, 1.0);
      const Eigen::Vector3d achieved =
          before.linear().transpose() *
          (world.base_T_camera().translation() - before.translation()) / world.control_period();
      const double error = (achieved - v).norm() / v.norm();
      double& slot = tick == 0 ? worst_from_rest : worst;
      slot = std::max(slot, error);
      if (tick > 0) {
        worst_rotation = std::max(worst_rotation, Eigen::AngleAxisd(before.linear().transpose() *
                                                                    world.base_T_camera().linear())
                                                      .angle());
      }
    }
  }
  EXPECT_LE(worst, 0.02);
  EXPECT_LE(worst_from_rest, 0.1);
  EXPECT_LE(worst_rotation, 1e-4);  // rad per tick at speed: w = 0 holds
  std::printf(
      "tool velocity tracking over a tick: max relative error %.3f %% at speed, %.3f %% in the "
      "first tick from rest; max rotation in a tick at speed %.2g rad\n",
      100 * worst, 100 * worst_from_rest, worst_rotation);
}

TEST(World, JointLimitsHoldWhenPushed) {
  World world(panda_description());
  const Kinematics& kin = world.kinematics();
  // Raw joint velocities straight into the upper limits, then into the lower ones.
  for (double sign : {1.0, -1.0}) {
    world.reset();
    const JointVector push = sign * kin.max_velocity();
    for (int tick = 0; tick < 100; ++tick) {
      world.step_joint_velocities(push);
      ASSERT_TRUE(kin.within_limits(world.q(), 1e-3)) << "tick " << tick;
    }
    // Every joint ends at its limit (within the controller's margin and a little).
    for (int i = 0; i < 7; ++i) {
      const double limit = sign > 0 ? kin.upper()[i] : kin.lower()[i];
      EXPECT_NEAR(world.q()[i], limit, 0.03) << "joint " << i;
    }
  }
  // A Cartesian command that drives the arm out to full stretch and beyond.
  world.reset();
  for (int tick = 0; tick < 150; ++tick) {
    const StepReport r = world.step(Eigen::Vector3d(0.0, 0.0, 0.4));
    ASSERT_TRUE(world.q().allFinite());
    ASSERT_TRUE(r.command.joint_velocities.allFinite());
    ASSERT_TRUE(kin.within_limits(world.q(), 1e-3)) << "tick " << tick;
  }
}

TEST(World, StaysFiniteNearSingularPoses) {
  World world(panda_description());
  const Kinematics& kin = world.kinematics();
  Eigen::VectorXd q(7);
  q << 0.0, 0.05, 0.0, -0.1, 0.0, 0.1, 0.7;  // nearly stretched straight up
  world.reset(q);
  Rng rng(6);
  for (int tick = 0; tick < 60; ++tick) {
    const Eigen::Vector3d v(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3));
    const StepReport r = world.step(v);
    ASSERT_TRUE(world.q().allFinite());
    ASSERT_TRUE(world.qd().allFinite());
    ASSERT_FALSE(r.command.fault);
    ASSERT_TRUE(kin.within_limits(world.q(), 1e-3));
  }
}

TEST(World, SameInputsGiveBitIdenticalRuns) {
  auto run = [](std::vector<std::uint8_t>& masks) {
    World world(panda_description());
    Rng rng(99);
    cv::Mat mask;
    JointVector q;
    for (int tick = 0; tick < 40; ++tick) {
      const Eigen::Vector3d v(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2),
                              rng.uniform(-0.1, 0.1));
      world.step(v);
      world.render_object_mask(mask);
      masks.insert(masks.end(), mask.data, mask.data + mask.total());
    }
    return world.q();
  };
  std::vector<std::uint8_t> ma, mb;
  const JointVector a = run(ma), b = run(mb);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * 7), 0);
  EXPECT_EQ(ma, mb);
}

TEST(World, WorldsOnSeparateThreadsGiveTheSameResults) {
  // The dataset generator runs one World per thread: they must not share state through Bullet.
  auto run = [](std::uint64_t seed) {
    World world(panda_description());
    Rng rng(seed);
    for (int tick = 0; tick < 30; ++tick) {
      world.step(Eigen::Vector3d(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), 0.0));
    }
    return world.q();
  };
  const JointVector a_alone = run(1), b_alone = run(2);
  JointVector a, b;
  std::thread ta([&] { a = run(1); });
  std::thread tb([&] { b = run(2); });
  ta.join();
  tb.join();
  EXPECT_EQ(std::memcmp(a.data(), a_alone.data(), sizeof(double) * 7), 0);
  EXPECT_EQ(std::memcmp(b.data(), b_alone.data(), sizeof(double) * 7), 0);
}

TEST(World, TheBallFollowsItsTrajectoryInWorldTime) {
  SceneConfig scene;
  scene.path = ObjectPath::line({0.4, 0.0, 0.05}, {0.0, 0.03, 0.0});
  World world(panda_description(), {}, scene);
  for (int i = 0; i < 25; ++i) world.step(Eigen::Vector3d::Zero());
  EXPECT_LT((world.base_p_object() - Eigen::Vector3d(0.4, 0.03, 0.05)).norm(), 1e-12);
  EXPECT_LT((world.base_T_camera() * world.camera_p_object() - world.base_p_object()).norm(),
            1e-12);
  // The virtual object's velocity is its path's (what a velocity feed-forward reads).
  EXPECT_LT((world.base_v_object() - Eigen::Vector3d(0.0, 0.03, 0.0)).norm(), 1e-9);
}

TEST(World, AtTheGraspPointTheCameraSeesTheTargetImage) {
  // Place the camera by IK so the ball sits at the virtual gripper's reach on the optical axis:
  // the rendered iconic image must then be the target image.
  for (double fov : {60.0, 70.0, 135.0}) {
    SceneConfig scene;
    scene.object = sim::ObjectShape::sphere(0.035);
    const Eigen::Vector3d ball(0.45, 0.05, 0.035);
    scene.path = ObjectPath::fixed(ball);
    World world(panda_description(), {.camera = {.fov_deg = fov, .resolution = 224}}, scene);
    const double d = world.grasp_distance();
    const Eigen::Isometry3d target = camera_pose_looking_along(
        ball + Eigen::Vector3d(0, 0, d), -Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY());
    const IkResult ik =
        solve_ik(world.kinematics(), world.camera_link(), target, panda::start_configuration());
    ASSERT_TRUE(ik.success) << fov;
    world.reset(ik.q);
    EXPECT_LT((world.base_p_grasp() - ball).norm(), 1e-5);
    cv::Mat mask, iconic;
    world.render_object_mask(mask);
    const vision::Detection det = vision::render_iconic_from_mask(mask, {.size = 224}, iconic);
    ASSERT_TRUE(det.detected());
    cv::Mat diff;
    cv::absdiff(iconic, vision::target_image({.size = 224}), diff);
    double worst = 0;
    cv::minMaxLoc(diff, nullptr, &worst);
    EXPECT_LE(worst, 8) << "fov " << fov;
  }
}

TEST(World, ControlTickAllocatesNothingAfterWarmUp) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "sanitizer build";
  World world(panda_description());
  cv::Mat mask, iconic;
  const vision::IconicConfig icfg{.size = 224};
  world.step(Eigen::Vector3d(0.01, 0, 0));
  world.render_object_mask(mask);
  vision::render_iconic_from_mask(mask, icfg, iconic);
  const seegrasp::test::AllocationScope scope;
  for (int i = 0; i < 10; ++i) {
    world.step(Eigen::Vector3d(0.01, 0.002 * i, -0.01));
    world.render_object_mask(mask);
    vision::render_iconic_from_mask(mask, icfg, iconic);
  }
  EXPECT_EQ(scope.count(), 0u);
}

TEST(World, FingersOpenKinematically) {
  World world(panda_description());
  world.set_finger_width(0.06);
  EXPECT_DOUBLE_EQ(world.finger_width(), 0.06);
  const RobotDescription& d = panda_description();
  const Eigen::Isometry3d hand = world.base_T_link(d.link_index("panda_hand"));
  const Eigen::Vector3d left =
      hand.inverse() * world.base_T_link(d.link_index("panda_leftfinger")).translation();
  EXPECT_NEAR(left.y(), 0.03, 1e-12);
  world.set_finger_width(1.0);  // clamped to the hand's 8 cm
  EXPECT_DOUBLE_EQ(world.finger_width(), 0.08);
  for (int i = 0; i < 25; ++i) world.step(Eigen::Vector3d(0.05, 0, 0));
  EXPECT_NEAR((world.bullet_base_T_link(d.link_index("panda_leftfinger")).translation() -
               world.base_T_link(d.link_index("panda_leftfinger")).translation())
                  .norm(),
              0, 1e-3);
}

TEST(World, RejectsBadInputs) {
  World world(panda_description());
  try {
    world.step(Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 0));
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("tool_velocity"), std::string::npos) << e.what();
  }
  EXPECT_EQ(world.ticks(), 0);  // nothing was stepped
  EXPECT_THROW(world.reset(Eigen::VectorXd::Zero(5)), ConfigError);
  EXPECT_THROW(world.step_joint_velocities(Eigen::VectorXd::Constant(7, std::nan(""))),
               ConfigError);
  EXPECT_THROW(world.set_finger_width(std::nan("")), ConfigError);
  try {
    World bad(panda_description(), {.camera_link = "panda_eye"});
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no link 'panda_eye'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(World(panda_description(), {.camera = {.fov_deg = 0}}), ConfigError);
  EXPECT_THROW(World(panda_description(), {.substeps_per_tick = 0}), ConfigError);
  SceneConfig bad_scene;
  bad_scene.object = sim::ObjectShape::sphere(-0.04);
  EXPECT_THROW(World(panda_description(), {}, bad_scene), ConfigError);
  bad_scene = SceneConfig{};
  bad_scene.start_q = Eigen::VectorXd::Zero(6);
  EXPECT_THROW(World(panda_description(), {}, bad_scene), ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
