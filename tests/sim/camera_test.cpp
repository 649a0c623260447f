#include "seegrasp/sim/camera.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/vision/iconic.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::sim {
namespace {

TEST(PinholeCamera, FocalLengthAndPrincipalPointFollowTheFov) {
  const PinholeCamera cam({.fov_deg = 90, .resolution = 224});
  EXPECT_NEAR(cam.focal_px(), 112.0, 1e-12);  // tan(45 deg) = 1
  EXPECT_DOUBLE_EQ(cam.principal_point().x, 111.5);
  // A point on the edge of the FOV projects onto the image edge (pixel-edge coordinate -0.5).
  const auto p = cam.project({-1, 0, 1});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x, -0.5, 1e-12);
  EXPECT_FALSE(cam.project({0, 0, -1}));
  const Eigen::Vector3d r = cam.ray({40.25, 200.5});
  const auto back = cam.project(3.0 * r);
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->x, 40.25, 1e-9);
  EXPECT_NEAR(back->y, 200.5, 1e-9);
}

TEST(PinholeCamera, RejectsBadFovAndResolution) {
  for (double fov : {0.0, -5.0, 180.0, 200.0, std::nan("")}) {
    try {
      PinholeCamera cam({.fov_deg = fov});
      FAIL() << "fov " << fov;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("CameraConfig.fov_deg"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("(0, 180)"), std::string::npos);
    }
  }
  EXPECT_THROW(PinholeCamera({.resolution = 0}), ConfigError);
  EXPECT_NO_THROW(PinholeCamera({.fov_deg = 135}));
  EXPECT_NO_THROW(PinholeCamera({.fov_deg = 60}));
}

class GraspDistance : public ::testing::TestWithParam<double> {};

TEST_P(GraspDistance, MakesTheBallsImageEqualTheTargetDisc) {
  const double fov = GetParam();
  const vision::TargetImageConfig target;
  for (double radius : {0.025, 0.035, 0.045}) {
    const double d = grasp_distance(radius, fov, target);
    EXPECT_GT(d, radius);
    for (int n : {224, 480}) {
      const PinholeCamera cam({.fov_deg = fov, .resolution = n});
      EXPECT_NEAR(on_axis_silhouette_radius(cam, radius, d), target.radius_fraction * n, 1e-9);
    }
    // End to end at 224: render the ball at D on the axis, make the iconic image, compare it
    // with the target image.
    const PinholeCamera cam({.fov_deg = fov, .resolution = 224});
    cv::Mat mask, iconic;
    render_sphere_mask(cam, {0, 0, d}, radius, mask);
    const vision::Detection det = vision::render_iconic_from_mask(mask, {.size = 224}, iconic);
    ASSERT_TRUE(det.detected());
    const vision::Circle t = vision::target_circle(224, target);
    EXPECT_NEAR(det.iconic.radius, std::sqrt(t.radius * t.radius + 1.0 / 12.0), 0.02);
    EXPECT_NEAR(det.iconic.centre.x, t.centre.x, 1e-6);
    cv::Mat diff;
    cv::absdiff(iconic, vision::target_image({.size = 224}, target), diff);
    double worst = 0;
    cv::minMaxLoc(diff, nullptr, &worst);
    EXPECT_LE(worst, 6);  // anti-aliased edge pixels only
  }
}

INSTANTIATE_TEST_SUITE_P(Fovs, GraspDistance, ::testing::Values(60.0, 70.0, 135.0));

TEST(GraspDistance, IsLongerForANarrowerFieldOfView) {
  // Paper §5.4: with a fixed target image the stopping distance depends on the FOV.
  EXPECT_GT(grasp_distance(0.04, 60), grasp_distance(0.04, 70));
  EXPECT_GT(grasp_distance(0.04, 70), grasp_distance(0.04, 135));
  EXPECT_NEAR(grasp_distance(0.08, 70) / grasp_distance(0.04, 70), 2.0, 1e-12);  // scale
  EXPECT_THROW(grasp_distance(-0.04, 70), ConfigError);
  EXPECT_THROW(grasp_distance(0.04, 0), ConfigError);
  EXPECT_THROW(grasp_distance(0.04, 70, {.radius_fraction = 0}), ConfigError);
}

TEST(CameraOrientation, LooksAlongTheAxisWithImageDownNearTheHint) {
  const Eigen::Matrix3d down =
      camera_rotation_looking_along(-Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY());
  EXPECT_LT((down - Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix()).norm(), 1e-12);
  const Eigen::Matrix3d side =
      camera_rotation_looking_along(Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ());
  EXPECT_LT((side.col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((side.col(1) + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_NEAR(side.determinant(), 1.0, 1e-12);
  const Eigen::Matrix3d tilted = camera_rotation_looking_along({1, 2, -3}, {0.3, -1, 0.2});
  EXPECT_LT((tilted.transpose() * tilted - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(tilted.determinant(), 1.0, 1e-12);
  EXPECT_THROW(camera_rotation_looking_along({0, 0, 1}, {0, 0, -2}), ConfigError);
  EXPECT_THROW(camera_rotation_looking_along({0, 0, 0}, {0, 1, 0}), ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
