#include "seegrasp/vision/target_image.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {
namespace {

TEST(TargetImage, IsTheAuthorsDiscAt480) {
  const cv::Mat image = target_image({.size = 480});
  ASSERT_EQ(image.rows, 480);
  const auto c = circle_from_mask(image);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->centre.x, 239.5, 1e-6);
  EXPECT_NEAR(c->centre.y, 239.5, 1e-6);
  EXPECT_NEAR(c->radius, 113.0, 0.01);
}

TEST(TargetImage, ScalesWithTheImageSize) {
  const Circle c = target_circle(224);
  EXPECT_NEAR(c.radius, 113.0 / 480.0 * 224, 1e-12);
  const auto measured = circle_from_mask(target_image({.size = 224}));
  ASSERT_TRUE(measured);
  EXPECT_NEAR(measured->radius, c.radius, 0.01);
  const cv::Mat rgb = target_image({.size = 64, .channels = 3});
  EXPECT_EQ(rgb.type(), CV_8UC3);
}

// Per-camera targets: the same object at the same distance through another lens. The reference
// camera gets its own disc back; a pinhole image scales with the focal length, 1 / tan(fov / 2).
TEST(TargetImage, ACameraTargetScalesWithTheFocalLength) {
  const TargetImageConfig reference;  // 113/480 at 70 deg
  EXPECT_NEAR(target_for_camera(reference, 70.0, 70.0).radius_fraction, reference.radius_fraction,
              1e-15);
  const double wide = target_for_camera(reference, 70.0, 135.0).radius_fraction;
  const double focal_ratio = std::tan(67.5 * M_PI / 180.0) / std::tan(35.0 * M_PI / 180.0);
  EXPECT_NEAR(reference.radius_fraction / wide, focal_ratio, 1e-12);
  EXPECT_NEAR(wide, 0.06828, 1e-4) << "6.6 px of a 96 px image";
  EXPECT_GT(target_for_camera(reference, 70.0, 60.0).radius_fraction, reference.radius_fraction);
  // There and back.
  const TargetImageConfig there = target_for_camera(reference, 70.0, 120.0);
  EXPECT_NEAR(target_for_camera(there, 120.0, 70.0).radius_fraction, reference.radius_fraction,
              1e-15);
  // A narrow lens whose disc would overflow the image, and FOVs outside (0, 180).
  for (const double fov : {20.0, 0.0, 180.0, std::nan("")}) {
    try {
      (void)target_for_camera(reference, 70.0, fov);
      ADD_FAILURE() << "fov " << fov << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("target_for_camera.fov_deg"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW((void)target_for_camera(reference, -5.0, 70.0), ConfigError);
}

TEST(TargetImage, RejectsBadFraction) {
  EXPECT_THROW(target_circle(224, {.radius_fraction = 0}), ConfigError);
  EXPECT_THROW(target_circle(224, {.radius_fraction = 0.7}), ConfigError);
  EXPECT_THROW(target_image({.size = 3}), ConfigError);
}

}  // namespace
}  // namespace seegrasp::vision
