#include "seegrasp/sim/inverse_kinematics.hpp"

#include <gtest/gtest.h>

#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/panda.hpp"
#include "sim_test_util.hpp"

namespace seegrasp::sim {
namespace {

class PandaIk : public ::testing::Test {
 protected:
  RobotDescription description = panda::load();
  Kinematics kin{description, panda::kCameraLink};
  KinematicState state = kin.make_state();
  int camera = description.link_index(panda::kCameraLink);
};

TEST_F(PandaIk, ReachesPosesOfRandomConfigurationsFromANearbySeed) {
  Rng rng(21);
  int solved = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::VectorXd q_true = test::random_q(kin, rng, 0.3);
    kin.forward(q_true, state);
    const Eigen::Isometry3d target = kin.base_T_link(state, camera);
    Eigen::VectorXd seed = q_true;
    for (int i = 0; i < 7; ++i) seed[i] += rng.uniform(-0.3, 0.3);
    const IkResult r = solve_ik(kin, camera, target, seed, {}, &state);
    if (!r.success) continue;
    ++solved;
    EXPECT_TRUE(kin.within_limits(r.q));
    kin.forward(r.q, state);
    EXPECT_LT((kin.base_T_link(state, camera).translation() - target.translation()).norm(), 1e-6);
    EXPECT_LT(r.orientation_error, 1e-5);
  }
  EXPECT_GE(solved, 28);  // a nearby seed almost always converges
}

TEST_F(PandaIk, PlacesTheCameraLookingDownOnARingAroundTheBall) {
  // The expert's start points: a ring around the ball's (vertical) axis, camera looking down.
  const Eigen::Vector3d ball(0.45, 0.0, 0.04);
  Eigen::VectorXd seed = panda::start_configuration();
  for (int k = 0; k < 8; ++k) {
    const double a = 2 * std::numbers::pi * k / 8;
    const Eigen::Vector3d position =
        ball + Eigen::Vector3d(0.15 * std::cos(a), 0.15 * std::sin(a), 0.35);
    const Eigen::Isometry3d target =
        camera_pose_looking_along(position, -Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY());
    const IkResult r = solve_ik(kin, camera, target, seed);
    ASSERT_TRUE(r.success) << "ring point " << k << ": " << r.position_error << " m, "
                           << r.orientation_error << " rad";
    kin.forward(r.q, state);
    EXPECT_LT((kin.base_T_link(state, camera).linear().col(2) + Eigen::Vector3d::UnitZ()).norm(),
              1e-5);
    seed = r.q;  // the next ring point starts from here, as the expert would
  }
}

TEST_F(PandaIk, PlacesTheCameraLookingHorizontallyForASideGrasp) {
  // A ball held in the air in front of the robot, the camera 0.2 m before it with the image
  // upright. (Low, close horizontal poses are outside the Panda's reach: joint 6 would need more
  // than its 3.75 rad.)
  const Eigen::Vector3d ball(0.8, 0.0, 0.55);
  const Eigen::Isometry3d target =
      camera_pose_looking_along(ball - Eigen::Vector3d(0.2, 0.03, -0.02), Eigen::Vector3d::UnitX(),
                                -Eigen::Vector3d::UnitZ());
  const IkResult r = solve_ik(kin, camera, target, panda::start_configuration());
  ASSERT_TRUE(r.success) << r.position_error << " m, " << r.orientation_error << " rad";
  kin.forward(r.q, state);
  EXPECT_LT((kin.base_T_link(state, camera).linear().col(2) - Eigen::Vector3d::UnitX()).norm(),
            1e-5);
}

TEST_F(PandaIk, UnreachableTargetFailsWithinTheLimits) {
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(3, 0, 0.5);
  const IkResult r = solve_ik(kin, camera, far, panda::start_configuration());
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(r.q.allFinite());
  EXPECT_TRUE(kin.within_limits(r.q));
  EXPECT_GT(r.position_error, 1.5);
  EXPECT_EQ(r.attempts, 9);  // the seed and every restart were tried
}

TEST_F(PandaIk, PositionOnlyIgnoresOrientation) {
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  target.translation() = Eigen::Vector3d(0.4, 0.2, 0.4);
  const IkResult r =
      solve_ik(kin, camera, target, panda::start_configuration(), {.orientation = false});
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.orientation_error, 0);
}

TEST_F(PandaIk, RejectsBadInputs) {
  const Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  EXPECT_THROW(solve_ik(kin, camera, target, Eigen::VectorXd::Zero(3)), ConfigError);
  EXPECT_THROW(solve_ik(kin, 42, target, panda::start_configuration()), ConfigError);
  EXPECT_THROW(solve_ik(kin, camera, target, panda::start_configuration(), {.max_iterations = 0}),
               ConfigError);
  Eigen::Isometry3d nan_target = target;
  nan_target.translation().x() = std::nan("");
  EXPECT_THROW(solve_ik(kin, camera, nan_target, panda::start_configuration()), ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
