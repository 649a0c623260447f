#include "seegrasp/vision/target_image.hpp"

#include <gtest/gtest.h>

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

TEST(TargetImage, RejectsBadFraction) {
  EXPECT_THROW(target_circle(224, {.radius_fraction = 0}), ConfigError);
  EXPECT_THROW(target_circle(224, {.radius_fraction = 0.7}), ConfigError);
  EXPECT_THROW(target_image({.size = 3}), ConfigError);
}

}  // namespace
}  // namespace seegrasp::vision
