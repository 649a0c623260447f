#include "seegrasp/sim/grasp_axis.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

namespace seegrasp::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// The object turned by `yaw` about the camera's optical axis (camera looking straight down on it).
Eigen::Matrix3d turned(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

TEST(GraspAxis, ABoxIsGraspedAcrossItsNarrowerSideWrappedToItsHalfTurn) {
  // Narrow along the object's x: the fingers (camera y) face it once x lies along y.
  const ObjectShape box = ObjectShape::box({0.015, 0.03, 0.04});
  EXPECT_NEAR(*grasp_axis_angle(box, turned(kPi / 2)), 0.0, 1e-12);
  EXPECT_NEAR(*grasp_axis_angle(box, turned(kPi / 2 + 0.3)), 0.3, 1e-12);
  EXPECT_NEAR(*grasp_axis_angle(box, turned(kPi / 2 - 0.3)), -0.3, 1e-12);
  // Half a turn is the same grasp; the angle never asks for more than a quarter turn.
  EXPECT_NEAR(*grasp_axis_angle(box, turned(-kPi / 2 + 0.3)), 0.3, 1e-12);
  EXPECT_NEAR(*grasp_axis_angle(box, turned(0.2)), -kPi / 2 + 0.2, 1e-12);
  for (double yaw = -4.0; yaw < 4.0; yaw += 0.01) {
    const double a = *grasp_axis_angle(box, turned(yaw));
    EXPECT_GT(a, -kPi / 2 - 1e-12);
    EXPECT_LE(a, kPi / 2 + 1e-12);
  }
  // The narrower side decides: the same box with its sides swapped turns a quarter further.
  const ObjectShape swapped = ObjectShape::box({0.03, 0.015, 0.04});
  EXPECT_NEAR(*grasp_axis_angle(swapped, turned(0.0)), 0.0, 1e-12);
  EXPECT_NEAR(grasp_axis_width(box, turned(0.7)), 0.03, 1e-12);
}

TEST(GraspAxis, ASquareBoxNeedsAtMostAnEighthTurn) {
  const ObjectShape square = ObjectShape::box({0.02, 0.0205, 0.03});
  for (double yaw = -4.0; yaw < 4.0; yaw += 0.01) {
    EXPECT_LE(std::abs(*grasp_axis_angle(square, turned(yaw))), kPi / 4 + 1e-12) << yaw;
  }
}

TEST(GraspAxis, TurningTheCameraTheAnglesWayReducesIt) {
  // command.hpp's sign: a positive yaw rate turns the camera by +psi about its own z.
  const ObjectShape box = ObjectShape::box({0.015, 0.03, 0.04});
  const Eigen::Matrix3d base_R_object = turned(1.0);
  Eigen::Matrix3d base_R_camera = Eigen::Matrix3d::Identity();
  double angle = *grasp_axis_angle(box, base_R_camera.transpose() * base_R_object);
  for (int i = 0; i < 200; ++i) {
    const double rate = 2.0 * angle;
    base_R_camera = base_R_camera * turned(rate * 0.04);
    const double next = *grasp_axis_angle(box, base_R_camera.transpose() * base_R_object);
    ASSERT_LE(std::abs(next), std::abs(angle) + 1e-12);
    angle = next;
  }
  EXPECT_LT(std::abs(angle), 0.01);
}

TEST(GraspAxis, RoundObjectsAndAnAxisSeenEndOnHaveNoAngle) {
  EXPECT_FALSE(grasp_axis_angle(ObjectShape::sphere(0.03), turned(0.4)));
  EXPECT_FALSE(grasp_axis_angle(ObjectShape::cylinder(0.03, 0.1), turned(0.4)));
  EXPECT_FALSE(grasp_axis_angle(ObjectShape::apple(0.03, 0.03, 0.028), turned(0.4)));
  // The box's narrow axis along the optical axis: nothing to line up in the image.
  const ObjectShape box = ObjectShape::box({0.015, 0.03, 0.04});
  const Eigen::Matrix3d x_along_z =
      Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_FALSE(grasp_axis_angle(box, x_along_z));
  EXPECT_NEAR(grasp_axis_width(ObjectShape::sphere(0.03), turned(0.4)), 0.06, 1e-12);
}

TEST(GraspAxis, ALyingCylinderIsGraspedAcrossItsAxis) {
  const ObjectShape can = ObjectShape::lying_cylinder(0.03, 0.09);
  // Lying as it rests (its axis along the camera's x when the object is not turned): the
  // fingers, along the camera's y, already close across it.
  const Eigen::Matrix3d lying =
      Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(std::abs(*grasp_axis_angle(can, turned(kPi / 2) * lying)), 0.0, 1e-12);
  EXPECT_NEAR(*grasp_axis_angle(can, turned(kPi / 2 + 0.4) * lying), 0.4, 1e-12);
  EXPECT_NEAR(grasp_axis_width(can, turned(0.3) * lying), 0.06, 1e-12);  // its diameter
  // Its body is the upright can's.
  const ObjectShape upright = ObjectShape::cylinder(0.03, 0.09);
  EXPECT_EQ(can.volume(), upright.volume());
  EXPECT_EQ(can.support(Eigen::Vector3d(0.3, 0.4, 0.5)), upright.support(Eigen::Vector3d(0.3, 0.4, 0.5)));
  EXPECT_TRUE(can.cylindrical());
  EXPECT_EQ(parse_shape("lying-cylinder", "--objects"), ObjectShape::Kind::LyingCylinder);
}

TEST(GraspAxis, InClutterTheFingersCloseAlongTheLineClearestOfTheNeighbours) {
  const Eigen::Vector3d at(0.5, 0.1, 0.02);
  EXPECT_FALSE(clearest_closing_line(at, {}));
  // Neighbours to the east and the north: the diagonal clears both by 45 degrees.
  const Eigen::Vector3d line =
      *clearest_closing_line(at, {at + Eigen::Vector3d(0.08, 0, 0), at + Eigen::Vector3d(0, 0.09, 0)});
  EXPECT_NEAR(std::abs(line.x()), std::sqrt(0.5), 0.01);
  EXPECT_NEAR(std::abs(line.y()), std::sqrt(0.5), 0.01);
  EXPECT_EQ(line.z(), 0.0);
  // One neighbour: the line across it.
  const Eigen::Vector3d across = *clearest_closing_line(at, {at + Eigen::Vector3d(0.07, 0.07, 0)});
  EXPECT_NEAR(std::abs(across.dot(Eigen::Vector3d(1, 1, 0).normalized())), 0.0, 0.02);
  // Its image angle is measured as a grasp axis's: along the camera's y is lined up.
  EXPECT_NEAR(*closing_line_angle(Eigen::Vector3d(0, 1, 0)), 0.0, 1e-12);
  EXPECT_NEAR(*closing_line_angle(Eigen::Vector3d(0, -1, 0)), 0.0, 1e-12);
  EXPECT_NEAR(*closing_line_angle(Eigen::Vector3d(1, 0, 0)), kPi / 2, 1e-12);
  EXPECT_FALSE(closing_line_angle(Eigen::Vector3d(0, 0, 1)));
}

}  // namespace
}  // namespace seegrasp::sim

namespace seegrasp::sim {
namespace {

TEST(GraspPoint, ATallCanOrBoxIsGraspedAFixedDepthBelowItsTopTheRestAtTheCentre) {
  // A 100 mm can: 25 mm below its lid, i.e. 25 mm above its centre.
  EXPECT_NEAR(grasp_point(ObjectShape::cylinder(0.03, 0.10)).z(), 0.025, 1e-12);
  EXPECT_NEAR(grasp_point(ObjectShape::box({0.02, 0.03, 0.045})).z(), 0.020, 1e-12);
  EXPECT_EQ(grasp_point(ObjectShape::box({0.02, 0.03, 0.045})).head<2>(), Eigen::Vector2d::Zero());
  // A short one (top within 25 mm of its centre) and the round shapes: the centre.
  EXPECT_EQ(grasp_point(ObjectShape::cylinder(0.03, 0.04)), Eigen::Vector3d::Zero());
  EXPECT_EQ(grasp_point(ObjectShape::sphere(0.035)), Eigen::Vector3d::Zero());
  EXPECT_EQ(grasp_point(ObjectShape::apple(0.035, 0.032, 0.03)), Eigen::Vector3d::Zero());
  EXPECT_EQ(grasp_point(ObjectShape::lying_cylinder(0.035, 0.1)), Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace seegrasp::sim
