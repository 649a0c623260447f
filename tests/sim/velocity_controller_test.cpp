#include "seegrasp/sim/velocity_controller.hpp"

#include <gtest/gtest.h>

#include "allocation_tracker.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/panda.hpp"
#include "sim_test_util.hpp"

namespace seegrasp::sim {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;

class PandaVelocityController : public ::testing::Test {
 protected:
  RobotDescription description = panda::load();
  Kinematics kin{description, panda::kCameraLink};
  KinematicState state = kin.make_state();
  int camera = description.link_index(panda::kCameraLink);
  CartesianVelocityController controller{kin, camera};

  // The tool-frame twist that joint velocities produce at the current state.
  Vector6 tool_twist(const JointVector& qd) {
    const Jacobian j = kin.jacobian(state, camera);
    const Eigen::Matrix3d rt = kin.base_T_link(state, camera).linear().transpose();
    Vector6 t;
    t.head<3>() = rt * (j.topRows<3>() * qd);
    t.tail<3>() = rt * (j.bottomRows<3>() * qd);
    return t;
  }
};

TEST_F(PandaVelocityController, AchievesTheToolVelocityExactlyAwayFromSingularities) {
  kin.forward(panda::start_configuration(), state);
  const Eigen::Vector3d v(0.1, -0.05, 0.08);
  const VelocityCommand cmd = controller.solve(state, v, nullptr, 0.004);
  EXPECT_FALSE(cmd.damped);
  EXPECT_FALSE(cmd.fault);
  EXPECT_EQ(cmd.frozen_joints, 0);
  EXPECT_DOUBLE_EQ(cmd.scale, 1.0);
  const Vector6 t = tool_twist(cmd.joint_velocities);
  EXPECT_LT((t.head<3>() - v).norm(), 1e-9);
  EXPECT_LT(t.tail<3>().norm(), 1e-9);  // zero angular velocity: the camera keeps its orientation
}

TEST_F(PandaVelocityController, ScalesTheWholeVectorToTheVelocityLimits) {
  kin.forward(panda::start_configuration(), state);
  const Eigen::Vector3d v(3.0, 2.0, -4.0);  // far beyond what the joints allow
  const VelocityCommand cmd = controller.solve(state, v, nullptr, 0.004);
  EXPECT_LT(cmd.scale, 1.0);
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE(std::abs(cmd.joint_velocities[i]), kin.max_velocity()[i] * (1 + 1e-12));
  }
  const Vector6 t = tool_twist(cmd.joint_velocities);
  EXPECT_LT((t.head<3>().normalized() - v.normalized()).norm(), 1e-9);  // direction kept
  EXPECT_NEAR(t.head<3>().norm(), cmd.scale * v.norm(), 1e-9);
}

TEST_F(PandaVelocityController, NeverCrossesAPositionLimitWithinTheHorizon) {
  Eigen::VectorXd q = panda::start_configuration();
  q[0] = kin.upper()[0] - 0.021;  // 1 mrad inside the 0.02 rad margin
  kin.forward(q, state);
  const double horizon = 0.04;
  Rng rng(8);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d v(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3));
    const VelocityCommand cmd = controller.solve(state, v, nullptr, horizon);
    const JointVector next = kin.positions(state) + horizon * cmd.joint_velocities;
    EXPECT_LE(next[0], kin.upper()[0] - 0.02 + 1e-12);
    EXPECT_TRUE(cmd.joint_velocities.allFinite());
  }
}

TEST_F(PandaVelocityController, StaysFiniteAtAndNearSingularPoses) {
  // Arm stretched straight up (shoulder and wrist singular), then ever closer to it.
  Eigen::VectorXd q(7);
  q << 0, 0, 0, kin.upper()[3], 0, kin.lower()[5], 0;
  for (double eps : {0.3, 0.1, 1e-2, 1e-4, 1e-8, 0.0}) {
    Eigen::VectorXd qe = q;
    qe[1] += eps;
    qe[3] -= eps;
    qe[5] += eps;
    kin.forward(qe, state);
    for (const Eigen::Vector3d& v : {Eigen::Vector3d(0, 0, 0.2), Eigen::Vector3d(0.1, 0.1, 0),
                                     Eigen::Vector3d(0, 0, -0.2), Eigen::Vector3d(0, 0, 0)}) {
      const Eigen::Matrix3d hold = kin.base_T_link(state, camera).linear();
      const VelocityCommand cmd = controller.solve(state, v, &hold, 0.004);
      EXPECT_TRUE(cmd.joint_velocities.allFinite()) << "eps " << eps;
      EXPECT_FALSE(cmd.fault);
      for (int i = 0; i < 7; ++i)
        EXPECT_LE(std::abs(cmd.joint_velocities[i]), kin.max_velocity()[i] + 1e-12);
    }
  }
  kin.forward(q, state);
  const VelocityCommand at_singularity = controller.solve(state, {0, 0, 0.2}, nullptr, 0.004);
  EXPECT_TRUE(at_singularity.damped);
  EXPECT_LT(at_singularity.min_singular_value, 0.04);
}

TEST_F(PandaVelocityController, HoldsTheOrientationAgainstDrift) {
  kin.forward(panda::start_configuration(), state);
  const Eigen::Matrix3d hold =
      kin.base_T_link(state, camera).linear() *
      Eigen::AngleAxisd(0.01, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const VelocityCommand cmd = controller.solve(state, Eigen::Vector3d::Zero(), &hold, 0.004);
  const Vector6 t = tool_twist(cmd.joint_velocities);
  // w = gain * rotation vector in the tool frame.
  EXPECT_LT((t.tail<3>() - 2.0 * 0.01 * Eigen::Vector3d(1, 2, 3).normalized()).norm(), 1e-9);
}

TEST_F(PandaVelocityController, AllocatesNothing) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "sanitizer build";
  kin.forward(panda::start_configuration(), state);
  const Eigen::Matrix3d hold = kin.base_T_link(state, camera).linear();
  VelocityCommand cmd = controller.solve(state, {0.1, 0, 0}, &hold, 0.004);
  const seegrasp::test::AllocationScope scope;
  for (int i = 0; i < 50; ++i) cmd = controller.solve(state, {0.1, 0.01 * i, 0}, &hold, 0.004);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(cmd.joint_velocities.allFinite());
}

TEST_F(PandaVelocityController, RejectsBadInputs) {
  kin.forward(panda::start_configuration(), state);
  try {
    controller.solve(state, {std::nan(""), 0, 0}, nullptr, 0.004);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("tool_velocity"), std::string::npos) << e.what();
  }
  EXPECT_THROW(controller.solve(state, {0, 0, 0}, nullptr, 0.0), ConfigError);
  EXPECT_THROW(CartesianVelocityController(kin, camera, {.velocity_limit_scale = 0}), ConfigError);
  EXPECT_THROW(CartesianVelocityController(kin, -1), ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
