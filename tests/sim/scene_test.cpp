#include "seegrasp/sim/scene.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {
namespace {

TEST(ObjectPath, FixedAndLine) {
  EXPECT_EQ(ObjectPath::fixed({1, 2, 3}).position(5.0), Eigen::Vector3d(1, 2, 3));
  const ObjectPath line = ObjectPath::line({0, 0, 0.1}, {0.03, 0, 0});
  EXPECT_LT((line.position(2.0) - Eigen::Vector3d(0.06, 0, 0.1)).norm(), 1e-15);
  EXPECT_EQ(line.kind(), ObjectPath::Kind::Line);
}

TEST(ObjectPath, CircleKeepsItsRadiusPlaneAndSpeed) {
  const Eigen::Vector3d centre(0.5, 0.1, 0.2), normal(0, 0.6, 0.8);
  const ObjectPath c = ObjectPath::circle(centre, 0.1, 0.03, normal);
  const double dt = 1e-4;
  for (double t : {0.0, 1.0, 7.3}) {
    const Eigen::Vector3d p = c.position(t);
    EXPECT_NEAR((p - centre).norm(), 0.1, 1e-12);
    EXPECT_NEAR((p - centre).dot(normal), 0.0, 1e-12);
    EXPECT_NEAR((c.position(t + dt) - c.position(t - dt)).norm() / (2 * dt), 0.03, 1e-6);
  }
  // Right-handed about the normal for a positive speed.
  const Eigen::Vector3d a = c.position(0) - centre, b = c.position(0.1) - centre;
  EXPECT_GT(a.cross(b).dot(normal), 0);
}

TEST(ObjectPath, CustomCallableAndBadValues) {
  const ObjectPath c =
      ObjectPath::custom([](double t) { return Eigen::Vector3d(t, 0, 0); });
  EXPECT_DOUBLE_EQ(c.position(0.5).x(), 0.5);
  const ObjectPath bad =
      ObjectPath::custom([](double) { return Eigen::Vector3d(std::nan(""), 0, 0); });
  EXPECT_THROW(bad.position(0), FormatError);
  EXPECT_THROW(ObjectPath::circle({0, 0, 0}, -0.1, 0.03), ConfigError);
  EXPECT_THROW(ObjectPath::circle({0, 0, 0}, 0.1, 0.03, Eigen::Vector3d::Zero()), ConfigError);
  EXPECT_THROW(ObjectPath::line({0, 0, 0}, {std::nan(""), 0, 0}), ConfigError);
  EXPECT_THROW(ObjectPath::custom(nullptr), ConfigError);
}

TEST(Table, TiltedSurfaceCarriesTheBall) {
  const TableConfig flat;
  EXPECT_EQ(flat.normal(), Eigen::Vector3d::UnitZ());
  EXPECT_LT((flat.ball_resting_at(0.3, 0.1, 0.04) - Eigen::Vector3d(0.3, 0.1, 0.04)).norm(), 1e-15);
  TableConfig tilted{.pivot = {0.5, 0, 0.1}, .tilt_deg = 30, .tilt_azimuth_deg = 90};
  const Eigen::Vector3d n = tilted.normal();
  EXPECT_NEAR(std::acos(n.z()) * 180 / std::numbers::pi, 30, 1e-12);
  EXPECT_NEAR(n.x(), 0, 1e-15);
  const Eigen::Vector3d ball = tilted.ball_resting_at(0.45, 0.1, 0.04);
  EXPECT_NEAR(tilted.signed_distance(ball), 0.04, 1e-12);  // touching the surface
  tilted.tilt_deg = 85;
  EXPECT_THROW(tilted.validate(), ConfigError);
}

TEST(SceneConfig, ValidatesTheObjectAndItsOrientation) {
  SceneConfig scene;
  EXPECT_NO_THROW(scene.validate());
  EXPECT_EQ(scene.start_q.size(), 7);
  scene.object = ObjectShape::sphere(0.0);
  EXPECT_THROW(scene.validate(), ConfigError);
  scene.object = ObjectShape::box({0.02, 0.02, 0.03});
  scene.base_R_object = 2.0 * Eigen::Matrix3d::Identity();
  EXPECT_THROW(scene.validate(), ConfigError);
  scene.base_R_object.setIdentity();
  scene.material.mass = -1;
  EXPECT_THROW(scene.validate(), ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
