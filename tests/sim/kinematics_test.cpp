#include "seegrasp/sim/kinematics.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "allocation_tracker.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/panda.hpp"
#include "sim_test_util.hpp"

namespace seegrasp::sim {
namespace {

constexpr double pi = std::numbers::pi;

class PandaKinematics : public ::testing::Test {
 protected:
  RobotDescription description = panda::load();
  Kinematics kin{description, panda::kCameraLink};
  KinematicState state = kin.make_state();
  int flange = description.link_index(panda::kFlangeLink);
  int tcp = description.link_index(panda::kTcpLink);
  int camera = description.link_index(panda::kCameraLink);
};

TEST_F(PandaKinematics, ChainIsTheSevenArmJoints) {
  ASSERT_EQ(kin.dof(), 7);
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(description.joints()[kin.dof_joint(i)].name, "panda_joint" + std::to_string(i + 1));
  }
  EXPECT_DOUBLE_EQ(kin.lower()[5], -0.0175);
  EXPECT_DOUBLE_EQ(kin.upper()[5], 3.7525);
}

TEST_F(PandaKinematics, MatchesTheReferencePoses) {
  // Values from the reference file (4 decimals).
  kin.forward(Eigen::VectorXd::Zero(7), state);
  EXPECT_NEAR(
      (kin.base_T_link(state, flange).translation() - Eigen::Vector3d(0.088, 0, 0.926)).norm(), 0,
      1e-4);
  EXPECT_NEAR(
      (kin.base_T_link(state, tcp).translation() - Eigen::Vector3d(0.088, 0, 0.8226)).norm(), 0,
      1e-4);
  Eigen::Matrix3d r0;
  r0 << 0.7071, 0.7071, 0, 0.7071, -0.7071, 0, 0, 0, -1;
  EXPECT_LT((kin.base_T_link(state, tcp).linear() - r0).cwiseAbs().maxCoeff(), 1e-4);

  kin.forward(panda::start_configuration(), state);
  EXPECT_NEAR(
      (kin.base_T_link(state, flange).translation() - Eigen::Vector3d(0.3069, 0, 0.5903)).norm(), 0,
      1e-4);
  EXPECT_NEAR(
      (kin.base_T_link(state, tcp).translation() - Eigen::Vector3d(0.3069, 0, 0.4869)).norm(), 0,
      1e-4);
  EXPECT_LT((kin.base_T_link(state, tcp).linear() -
             Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  // ... and exactly (1e-9) against the independent DH model at both poses.
  for (const Eigen::VectorXd& q :
       {Eigen::VectorXd(Eigen::VectorXd::Zero(7)), panda::start_configuration()}) {
    kin.forward(q, state);
    EXPECT_LT((kin.base_T_link(state, tcp).matrix() - test::panda_tcp_mdh(q)).cwiseAbs().maxCoeff(),
              1e-9);
  }
}

TEST_F(PandaKinematics, AgreesWithAnIndependentDhModelAtRandomPoses) {
  Rng rng(11);
  double worst_position = 0, worst_rotation = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::VectorXd q = test::random_q(kin, rng);
    kin.forward(q, state);
    for (const auto& [link, expected] :
         {std::pair{flange, test::panda_flange_mdh(q)}, std::pair{tcp, test::panda_tcp_mdh(q)}}) {
      const Eigen::Matrix4d got = kin.base_T_link(state, link).matrix();
      worst_position = std::max(
          worst_position, (got.topRightCorner<3, 1>() - expected.topRightCorner<3, 1>()).norm());
      worst_rotation = std::max(
          worst_rotation,
          (got.topLeftCorner<3, 3>() - expected.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LE(worst_position, 1e-9);
  EXPECT_LE(worst_rotation, 1e-9);
  RecordProperty("fk_max_position_error_m", std::to_string(worst_position));
  std::printf("FK vs MDH over 300 random poses: max position error %.3g m, rotation %.3g\n",
              worst_position, worst_rotation);
}

TEST_F(PandaKinematics, CameraSitsOnTheHandAxisWithTheToolOrientation) {
  Rng rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    kin.forward(test::random_q(kin, rng), state);
    const Eigen::Isometry3d& c = kin.base_T_link(state, camera);
    const Eigen::Isometry3d& t = kin.base_T_link(state, tcp);
    EXPECT_LT((c.linear() - t.linear()).norm(), 1e-12);  // image axes = tool axes
    // The TCP is on the optical axis, 0.1034 - 0.0584 m ahead of the camera.
    EXPECT_LT((c.inverse() * t.translation() - Eigen::Vector3d(0, 0, 0.045)).norm(), 1e-12);
  }
}

TEST_F(PandaKinematics, JacobianMatchesFiniteDifferences) {
  Rng rng(5);
  const double h = 1e-6;
  double worst = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = test::random_q(kin, rng, 0.01);
    const Eigen::Vector3d point(0.01, -0.02, 0.05);  // a point of the camera link
    kin.forward(q, state);
    const Jacobian j = kin.jacobian(state, camera, point);
    ASSERT_EQ(j.cols(), 7);
    for (int i = 0; i < 7; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      kin.forward(qp, state);
      const Eigen::Isometry3d tp = kin.base_T_link(state, camera);
      kin.forward(qm, state);
      const Eigen::Isometry3d tm = kin.base_T_link(state, camera);
      const Eigen::Vector3d v = (tp * point - tm * point) / (2 * h);
      const Eigen::AngleAxisd w(tp.linear() * tm.linear().transpose());
      const Eigen::Vector3d omega = w.angle() * w.axis() / (2 * h);
      worst = std::max(worst, (j.col(i).head<3>() - v).cwiseAbs().maxCoeff());
      worst = std::max(worst, (j.col(i).tail<3>() - omega).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-7);
}

TEST_F(PandaKinematics, ForwardAndJacobianAllocateNothing) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "sanitizer build";
  const JointVector q = panda::start_configuration();
  Jacobian j;
  kin.forward(q, state);
  kin.jacobian(state, camera, Eigen::Vector3d::Zero(), j);
  const seegrasp::test::AllocationScope scope;
  for (int i = 0; i < 100; ++i) {
    kin.forward(q, state);
    kin.jacobian(state, camera, Eigen::Vector3d::Zero(), j);
  }
  EXPECT_EQ(scope.count(), 0u);
}

TEST_F(PandaKinematics, FingersFollowTheirOffChainPosition) {
  const int finger = description.joint_index(panda::kFingerJoint);
  const int left = description.link_index("panda_leftfinger");
  const int right = description.link_index("panda_rightfinger");
  kin.set_off_chain_position(state, finger, 0.03);
  kin.forward(panda::start_configuration(), state);
  const Eigen::Isometry3d hand = kin.base_T_link(state, description.link_index(panda::kHandLink));
  EXPECT_NEAR((hand.inverse() * kin.base_T_link(state, left).translation() -
               Eigen::Vector3d(0, 0.03, 0.0584))
                  .norm(),
              0, 1e-12);
  EXPECT_NEAR((hand.inverse() * kin.base_T_link(state, right).translation() -
               Eigen::Vector3d(0, -0.03, 0.0584))
                  .norm(),
              0, 1e-12);  // the mimic finger
  EXPECT_THROW(kin.set_off_chain_position(state, kin.dof_joint(0), 0.1), ConfigError);
  EXPECT_THROW(kin.set_off_chain_position(state, finger, std::nan("")), ConfigError);
}

TEST_F(PandaKinematics, RejectsBadJointVectors) {
  try {
    kin.forward(Eigen::VectorXd::Zero(6), state);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("has 6 entries, expected 7"), std::string::npos)
        << e.what();
  }
  Eigen::VectorXd q = panda::start_configuration();
  q[3] = std::numeric_limits<double>::infinity();
  try {
    kin.forward(q, state);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("q[3] = inf (joint 'panda_joint4')"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(Kinematics(description, "no_such_link"), ConfigError);
  EXPECT_THROW(kin.base_T_link(state, 99), ConfigError);
}

TEST(Kinematics, HandlesPrismaticAndOffAxisJoints) {
  const RobotDescription d = RobotDescription::parse(R"(<?xml version="1.0"?>
    <robot name="slider_arm">
      <link name="base"/><link name="carriage"/><link name="arm"/><link name="tip"/>
      <joint name="slide" type="prismatic"><parent link="base"/><child link="carriage"/>
        <axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
      <joint name="spin" type="continuous"><parent link="carriage"/><child link="arm"/>
        <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit effort="10" velocity="3"/></joint>
      <joint name="fix" type="fixed"><parent link="arm"/><child link="tip"/>
        <origin xyz="0.2 0 0"/></joint>
    </robot>)");
  const Kinematics kin(d, "tip");
  ASSERT_EQ(kin.dof(), 2);
  KinematicState s = kin.make_state();
  Eigen::VectorXd q(2);
  q << 0.3, pi / 2;
  kin.forward(q, s);
  // Slide 0.3 along x, up 0.1, then turning +90 deg about y sends the 0.2 m arm to -z.
  EXPECT_LT((kin.base_T_link(s, 3).translation() - Eigen::Vector3d(0.3, 0, 0.1 - 0.2)).norm(),
            1e-12);
  const Jacobian j = kin.jacobian(s, 3);
  EXPECT_LT((j.col(0) - (Eigen::Matrix<double, 6, 1>() << 1, 0, 0, 0, 0, 0).finished()).norm(),
            1e-12);
  // Rotation about +y at the arm origin: v = w x r = (0,1,0) x (0,0,-0.2) = (-0.2, 0, 0).
  EXPECT_LT((j.col(1) - (Eigen::Matrix<double, 6, 1>() << -0.2, 0, 0, 0, 1, 0).finished()).norm(),
            1e-12);
}

}  // namespace
}  // namespace seegrasp::sim
