#include "seegrasp/vision/color_segmentation.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/image_io.hpp"

namespace seegrasp::vision {
namespace {

// A grey table with two orange discs (a big and a small one), a blue disc and seeded noise.
cv::Mat scene() {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(120, 120, 120));
  Rng rng(5);
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c)
      for (int k = 0; k < 3; ++k)
        image.at<cv::Vec3b>(r, c)[k] = static_cast<std::uint8_t>(110 + rng.below(20));
  cv::circle(image, {200, 120}, 40, cv::Scalar(0, 128, 255), cv::FILLED);  // orange, BGR
  cv::circle(image, {50, 50}, 12, cv::Scalar(0, 128, 255), cv::FILLED);
  cv::circle(image, {60, 180}, 50, cv::Scalar(255, 0, 0), cv::FILLED);  // blue, bigger
  return image;
}

const HsvRange kOrange{.hue_min = 10, .hue_max = 20, .saturation_min = 150, .value_min = 150};

TEST(ColorSegmentation, KeepsTheLargestBlobOfTheColour) {
  const Segmentation s = segment_color(scene(), {.range = kOrange});
  ASSERT_TRUE(s.found);
  const auto c = circle_from_mask(s.mask);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->centre.x, 200, 0.5);
  EXPECT_NEAR(c->centre.y, 120, 0.5);
  EXPECT_NEAR(c->radius, 40, 1.0);
  EXPECT_NEAR(s.box.x + s.box.width / 2.0, 200.5, 1.0);
  EXPECT_GT(s.area_px, 4500);
}

TEST(ColorSegmentation, HonoursTheChannelOrder) {
  cv::Mat rgb;
  cv::cvtColor(scene(), rgb, cv::COLOR_BGR2RGB);
  const Segmentation s = segment_color(rgb, {.range = kOrange, .channel_order = ChannelOrder::Rgb});
  ASSERT_TRUE(s.found);
  EXPECT_NEAR(s.box.x + s.box.width / 2.0, 200.5, 1.0);
}

TEST(ColorSegmentation, HueRangeWrapsAroundForRed) {
  cv::Mat image(100, 100, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::circle(image, {30, 30}, 10, cv::Scalar(10, 0, 255), cv::FILLED);  // hue ~ 179
  cv::circle(image, {70, 70}, 20, cv::Scalar(0, 10, 255), cv::FILLED);  // hue ~ 1
  const HsvRange red{.hue_min = 170, .hue_max = 8, .saturation_min = 150, .value_min = 150};
  const Segmentation s = segment_color(image, {.range = red, .open_kernel_px = 0});
  ASSERT_TRUE(s.found);
  EXPECT_NEAR(s.box.x + s.box.width / 2.0, 70.5, 1.0);
  const Segmentation only_high = segment_color(
      image, {.range = {.hue_min = 170, .hue_max = 179, .saturation_min = 150, .value_min = 150}});
  ASSERT_TRUE(only_high.found);
  EXPECT_NEAR(only_high.box.x + only_high.box.width / 2.0, 30.5, 1.0);
}

TEST(ColorSegmentation, NoBlobIsNotFound) {
  const HsvRange green{.hue_min = 50, .hue_max = 70, .saturation_min = 150, .value_min = 150};
  const Segmentation s = segment_color(scene(), {.range = green});
  EXPECT_FALSE(s.found);
  EXPECT_EQ(cv::countNonZero(s.mask), 0);
  EXPECT_EQ(s.mask.size(), cv::Size(320, 240));
}

TEST(ColorSegmentation, RejectsBadConfigAndImages) {
  EXPECT_THROW(segment_color(scene(), {.range = {.hue_min = 190}}), ConfigError);
  EXPECT_THROW(segment_color(scene(), {.range = {.value_min = 200, .value_max = 100}}),
               ConfigError);
  EXPECT_THROW(segment_color(scene(), {.min_area_px = 0}), ConfigError);
  EXPECT_THROW(segment_color(cv::Mat::zeros(10, 10, CV_8UC1), {}), ConfigError);
}

TEST(ImageIo, PngRoundTripIsLossless) {
  const std::filesystem::path dir =
      std::filesystem::path(SEEGRASP_BINARY_DIR) / "tests" / "vision_image_io";
  std::filesystem::create_directories(dir);
  const cv::Mat image = scene();
  write_png(dir / "scene.png", image);
  const cv::Mat back = read_image_bgr(dir / "scene.png");
  ASSERT_EQ(back.size(), image.size());
  EXPECT_EQ(cv::countNonZero(cv::Mat(back != image).reshape(1)), 0);
  EXPECT_THROW(write_png(dir / "x.png", cv::Mat::zeros(4, 4, CV_32FC1)), ConfigError);
  EXPECT_THROW(write_png(dir / "no/such/dir/x.png", image), FileError);
  EXPECT_THROW(read_image_bgr(dir / "missing.png"), FileError);
}

}  // namespace
}  // namespace seegrasp::vision
