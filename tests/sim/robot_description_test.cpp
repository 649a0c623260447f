#include "seegrasp/sim/robot_description.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/panda.hpp"

namespace seegrasp::sim {
namespace {

// The message of the FormatError that parsing `xml` throws ("" if it does not throw).
std::string parse_error(const std::string& xml) {
  try {
    RobotDescription::parse(xml, "inline_test.urdf");
  } catch (const FormatError& e) {
    return e.what();
  }
  return "";
}

// A two-link robot with one joint whose XML is `joint` (parent "base", child "arm").
std::string one_joint(const std::string& joint, const std::string& arm_inertial = "") {
  return R"(<?xml version="1.0"?><robot name="r"><link name="base"/><link name="arm">)" +
         arm_inertial + "</link>" + joint + "</robot>";
}

TEST(RobotDescription, LoadsThePanda) {
  const RobotDescription d = panda::load();
  EXPECT_EQ(d.name(), "franka_panda");
  ASSERT_EQ(d.links().size(), 14u);
  ASSERT_EQ(d.joints().size(), 13u);
  EXPECT_EQ(d.links()[0].name, "panda_link0");
  for (std::size_t i = 0; i < d.joints().size(); ++i) {
    EXPECT_EQ(d.joints()[i].child_link, static_cast<int>(i) + 1);  // documented invariant
    EXPECT_LT(d.joints()[i].parent_link, d.joints()[i].child_link);
  }
  const Joint& j4 = d.joints()[d.joint_index("panda_joint4")];
  EXPECT_EQ(j4.type, JointType::Revolute);
  EXPECT_DOUBLE_EQ(j4.lower, -3.0718);
  EXPECT_DOUBLE_EQ(j4.upper, -0.0698);
  EXPECT_DOUBLE_EQ(j4.max_velocity, 2.1750);
  EXPECT_DOUBLE_EQ(j4.max_effort, 87);
  EXPECT_DOUBLE_EQ(d.joints()[d.joint_index("panda_joint7")].max_velocity, 2.61);
  const Joint& f2 = d.joints()[d.joint_index("panda_finger_joint2")];
  ASSERT_TRUE(f2.mimic);
  EXPECT_EQ(f2.mimic->joint, d.joint_index("panda_finger_joint1"));
  EXPECT_EQ(f2.type, JointType::Prismatic);
  EXPECT_DOUBLE_EQ(f2.axis.y(), -1);
  const Link& l1 = d.links()[d.link_index("panda_link1")];
  ASSERT_TRUE(l1.inertial);
  EXPECT_DOUBLE_EQ(l1.inertial->mass, 2.7907);
  EXPECT_DOUBLE_EQ(l1.inertial->inertia(1, 2), -0.002485);
  EXPECT_DOUBLE_EQ(l1.inertial->inertia(2, 1), -0.002485);
  EXPECT_FALSE(d.links()[d.link_index("panda_hand_tcp")].inertial);  // massless frame
  EXPECT_GE(l1.collisions.size(), 1u);
  EXPECT_NEAR(d.total_mass(), 16.94253, 1e-9);
}

TEST(RobotDescription, LoadsAnyChainOfSupportedJoints) {
  const std::string xml = R"(<?xml version="1.0"?>
    <robot name="slider_arm">
      <link name="base"/>
      <link name="carriage"><inertial><mass value="1"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
        <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
        <collision><geometry><cylinder radius="0.02" length="0.2"/></geometry></collision>
        <collision><geometry><mesh filename="ignored.stl"/></geometry></collision></link>
      <link name="tip"/>
      <joint name="slide" type="prismatic"><parent link="base"/><child link="carriage"/>
        <axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
      <joint name="spin" type="continuous"><parent link="carriage"/><child link="arm"/>
        <origin xyz="0 0 0.1"/><axis xyz="0 0 2"/><limit effort="10" velocity="3"/></joint>
      <joint name="fix" type="fixed"><parent link="arm"/><child link="tip"/>
        <origin xyz="0.2 0 0"/></joint>
    </robot>)";
  const RobotDescription d = RobotDescription::parse(xml);
  ASSERT_EQ(d.joints().size(), 3u);
  const Joint& spin = d.joints()[d.joint_index("spin")];
  EXPECT_EQ(spin.type, JointType::Continuous);
  EXPECT_TRUE(std::isinf(spin.lower) && spin.lower < 0);
  EXPECT_DOUBLE_EQ(spin.axis.z(), 1.0);                             // normalised
  EXPECT_EQ(d.links()[d.link_index("arm")].collisions.size(), 1u);  // the mesh is skipped
  EXPECT_DOUBLE_EQ(d.links()[d.link_index("arm")].inertial->com.x(), 0.1);
}

TEST(RobotDescription, RotatesTheInertiaIntoLinkAxes) {
  const RobotDescription d = RobotDescription::parse(
      one_joint(R"(<joint name="j" type="fixed"><parent link="base"/><child link="arm"/></joint>)",
                R"(<inertial><origin rpy="0 0 1.5707963267948966"/><mass value="1"/>
         <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial>)"));
  const Eigen::Matrix3d& i = d.links()[1].inertial->inertia;
  EXPECT_NEAR(i(0, 0), 2, 1e-12);  // the inertial frame is turned 90 deg about z
  EXPECT_NEAR(i(1, 1), 1, 1e-12);
  EXPECT_NEAR(i(2, 2), 3, 1e-12);
}

TEST(RobotDescription, MalformedUrdfNamesTheFileAndTheElement) {
  // urdfdom's own complaint (captured from console_bridge): a revolute joint without limits.
  std::string m = parse_error(one_joint(
      R"(<joint name="elbow_without_limits" type="revolute"><parent link="base"/>
         <child link="arm"/><axis xyz="0 0 1"/></joint>)"));
  EXPECT_NE(m.find("inline_test.urdf"), std::string::npos) << m;
  EXPECT_NE(m.find("elbow_without_limits"), std::string::npos) << m;

  // A joint whose child link does not exist.
  m = parse_error(R"(<robot name="r"><link name="base"/>
      <joint name="j" type="fixed"><parent link="base"/><child link="ghost_link"/></joint></robot>)");
  EXPECT_NE(m.find("ghost_link"), std::string::npos) << m;

  // Not XML at all.
  m = parse_error("this is not <xml");
  EXPECT_NE(m.find("inline_test.urdf"), std::string::npos) << m;
  EXPECT_NE(m.find("invalid URDF"), std::string::npos) << m;
}

TEST(RobotDescription, RejectsWhatUrdfdomLetsThrough) {
  const std::string floating = parse_error(one_joint(
      R"(<joint name="free_joint" type="floating"><parent link="base"/><child link="arm"/></joint>)"));
  EXPECT_NE(floating.find("joint 'free_joint' has type floating"), std::string::npos) << floating;

  const std::string no_speed = parse_error(one_joint(
      R"(<joint name="lazy" type="revolute"><parent link="base"/><child link="arm"/>
         <limit lower="-1" upper="1" effort="1" velocity="0"/></joint>)"));
  EXPECT_NE(no_speed.find("joint 'lazy' <limit> velocity = 0"), std::string::npos) << no_speed;

  const std::string inverted = parse_error(one_joint(
      R"(<joint name="upside" type="prismatic"><parent link="base"/><child link="arm"/>
         <limit lower="1" upper="-1" effort="1" velocity="1"/></joint>)"));
  EXPECT_NE(inverted.find("joint 'upside' <limit> lower = 1, upper = -1"), std::string::npos)
      << inverted;

  const std::string zero_axis = parse_error(one_joint(
      R"(<joint name="pointless" type="revolute"><parent link="base"/><child link="arm"/>
         <axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)"));
  EXPECT_NE(zero_axis.find("joint 'pointless' <axis>"), std::string::npos) << zero_axis;

  const std::string bad_inertia = parse_error(one_joint(
      R"(<joint name="j" type="fixed"><parent link="base"/><child link="arm"/></joint>)",
      R"(<inertial><mass value="1"/><inertia ixx="1" ixy="5" ixz="0" iyy="1" iyz="0" izz="1"/>
         </inertial>)"));
  EXPECT_NE(bad_inertia.find("link 'arm' <inertial> inertia is not positive semi-definite"),
            std::string::npos)
      << bad_inertia;

  const std::string mimic = parse_error(one_joint(
      R"(<joint name="follower" type="revolute"><parent link="base"/><child link="arm"/>
         <limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="nobody"/></joint>)"));
  EXPECT_NE(mimic.find("joint 'follower' mimics unknown joint 'nobody'"), std::string::npos)
      << mimic;
}

TEST(RobotDescription, MissingFileIsAFileErrorNamingThePath) {
  try {
    RobotDescription::load_file("/nonexistent/robot.urdf");
    FAIL() << "no exception";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
  }
}

TEST(RobotDescription, UnknownNamesAreConfigErrors) {
  const RobotDescription d = panda::load();
  EXPECT_FALSE(d.find_link("panda_link9"));
  try {
    d.link_index("panda_link9");
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no link 'panda_link9'"), std::string::npos);
  }
  EXPECT_THROW(d.joint_index("panda_joint0"), ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
