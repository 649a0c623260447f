#include "seegrasp/vision/iconic.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "allocation_tracker.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/vision/circle.hpp"

namespace seegrasp::vision {
namespace {

// An anti-aliased disc in a source image of any size (draw_disc works on any 8-bit image).
cv::Mat disc_mask(cv::Size size, cv::Point2d centre, double radius) {
  cv::Mat mask(size, CV_8UC1);
  draw_disc(Circle{centre, radius}, mask);
  return mask;
}

bool all_black(const cv::Mat& image) { return cv::countNonZero(image.reshape(1)) == 0; }

TEST(CircleFromMask, RecoversCentreAndRadiusOfAnAntiAliasedDisc) {
  const cv::Mat mask = disc_mask({200, 150}, {91.3, 70.8}, 23.7);
  const auto c = circle_from_mask(mask);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->centre.x, 91.3, 0.01);
  EXPECT_NEAR(c->centre.y, 70.8, 0.01);
  // draw_disc's area is pi (r^2 + 1/12): the equal-area radius exceeds r by ~1/(24 r).
  EXPECT_NEAR(c->radius, std::sqrt(23.7 * 23.7 + 1.0 / 12.0), 0.01);
}

TEST(CircleFromMask, UsesCoverageWeightsNotJustNonZeroPixels) {
  cv::Mat mask = cv::Mat::zeros(10, 10, CV_8UC1);
  mask.at<std::uint8_t>(5, 2) = 255;
  mask.at<std::uint8_t>(5, 3) = 85;  // one third covered
  const auto weighted = circle_from_mask(mask, MaskEncoding::Coverage);
  const auto binary = circle_from_mask(mask, MaskEncoding::Binary);
  ASSERT_TRUE(weighted && binary);
  EXPECT_NEAR(weighted->centre.x, (2.0 * 255 + 3.0 * 85) / 340.0, 1e-12);
  EXPECT_NEAR(weighted->radius, std::sqrt((340.0 / 255.0) / std::numbers::pi), 1e-12);
  EXPECT_NEAR(binary->centre.x, 2.5, 1e-12);
  EXPECT_NEAR(binary->radius, std::sqrt(2.0 / std::numbers::pi), 1e-12);
}

TEST(CircleFromMask, EmptyMaskIsNoCircle) {
  EXPECT_FALSE(circle_from_mask(cv::Mat::zeros(20, 30, CV_8UC1)));
}

TEST(CircleFromMask, RejectsWrongMaskType) {
  EXPECT_THROW(circle_from_mask(cv::Mat::zeros(20, 30, CV_32FC1)), ConfigError);
  EXPECT_THROW(circle_from_mask(cv::Mat()), ConfigError);
}

TEST(CircleFromMask, ReadsTheElongationAndDirectionOfARotatedRectangle) {
  // A 120 x 40 px rectangle turned by 30 degrees: its second moments are those of an ellipse with
  // semi-axes in the ratio 3, the major axis at 30 degrees (image axes, y down).
  cv::Mat mask = cv::Mat::zeros(200, 200, CV_8UC1);
  const cv::RotatedRect box({100.0f, 90.0f}, {120.0f, 40.0f}, 30.0f);
  cv::Point2f corners[4];
  box.points(corners);
  std::vector<cv::Point> polygon;
  for (const auto& p : corners) polygon.emplace_back(cvRound(p.x), cvRound(p.y));
  cv::fillConvexPoly(mask, polygon, 255);
  const auto c = circle_from_mask(mask);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->elongation, 3.0, 0.1);  // the rasteriser adds a boundary row
  EXPECT_NEAR(c->angle, 30.0 * std::numbers::pi / 180.0, 0.02);
  // A disc has none: elongation 1 to within the pixel grid.
  const auto round = circle_from_mask(disc_mask({200, 150}, {91.3, 70.8}, 23.7));
  ASSERT_TRUE(round);
  EXPECT_NEAR(round->elongation, 1.0, 1e-3);
}

TEST(IconicImage, EllipseShapeDrawsTheSilhouettesMomentsAndKeepsRoundOnesADisc) {
  const IconicConfig ellipse{.size = 96, .shape = IconicShape::Ellipse};
  for (const double angle : {-1.2, -0.4, 0.0, 0.7, 1.5}) {
    const Circle seen{{47.0, 52.0}, 14.0, 2.2, angle};
    const auto result = iconic_from_circle(seen, {96, 96}, ellipse);
    ASSERT_TRUE(result.detection.detected());
    const auto measured = circle_from_mask(result.image);
    ASSERT_TRUE(measured);
    EXPECT_NEAR(measured->centre.x, 47.0, 0.02) << angle;
    EXPECT_NEAR(measured->centre.y, 52.0, 0.02) << angle;
    EXPECT_NEAR(measured->radius, 14.0, 0.1) << angle;  // the size cue is the disc's
    EXPECT_NEAR(measured->elongation, 2.2, 0.05) << angle;
    EXPECT_NEAR(measured->angle, angle, 0.01) << angle;
  }
  // Below the threshold, and with the paper's disc shape, the same detection is the disc.
  const Circle slight{{47.0, 52.0}, 14.0, 1.1, 0.5};
  const auto kept = iconic_from_circle(slight, {96, 96}, ellipse);
  EXPECT_EQ(kept.detection.iconic.elongation, 1.0);
  const IconicConfig disc{.size = 96};
  const auto paper = iconic_from_circle(Circle{{47.0, 52.0}, 14.0, 2.2, 0.5}, {96, 96}, disc);
  const auto plain = iconic_from_circle(Circle{{47.0, 52.0}, 14.0}, {96, 96}, disc);
  EXPECT_EQ(cv::norm(paper.image, plain.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(kept.image, plain.image, cv::NORM_INF), 0.0);
}

TEST(IconicImage, NonFiniteOrImpossibleElongationIsInvalidInput) {
  const IconicConfig ellipse{.size = 96, .shape = IconicShape::Ellipse};
  for (const Circle bad : {Circle{{40, 40}, 10, std::nan(""), 0.0}, Circle{{40, 40}, 10, 0.5, 0.0},
                           Circle{{40, 40}, 10, 2.0, std::numeric_limits<double>::infinity()}}) {
    const auto result = iconic_from_circle(bad, {96, 96}, ellipse);
    EXPECT_EQ(result.detection.status, DetectionStatus::InvalidInput);
    EXPECT_TRUE(all_black(result.image));
  }
  EXPECT_THROW((IconicConfig{.min_elongation = 0.9}.validate()), ConfigError);
  EXPECT_EQ(parse_iconic_shape("ellipse", "x"), IconicShape::Ellipse);
  EXPECT_THROW(parse_iconic_shape("oval", "--iconic"), ConfigError);
}

TEST(CircleFromBox, UsesTheCentreAndTheInscribedEllipsesEqualAreaRadius) {
  const Circle c = circle_from_box(cv::Rect2d(10, 20, 40, 10));
  EXPECT_DOUBLE_EQ(c.centre.x, 30);
  EXPECT_DOUBLE_EQ(c.centre.y, 25);
  EXPECT_DOUBLE_EQ(c.radius, 10);  // sqrt(40 * 10) / 2
  EXPECT_THROW(circle_from_box(cv::Rect2d(0, 0, -1, 5)), ConfigError);
  EXPECT_THROW(circle_from_box(cv::Rect2d(std::nan(""), 0, 1, 5)), ConfigError);
}

TEST(SourceCrop, KeepsTheCentreSquareOfAWideImage) {
  const SourceCrop crop = SourceCrop::for_sizes({640, 480}, 224);
  EXPECT_DOUBLE_EQ(crop.offset_x, 80);
  EXPECT_DOUBLE_EQ(crop.offset_y, 0);
  EXPECT_DOUBLE_EQ(crop.scale, 224.0 / 480.0);
  // Image centre to image centre, crop corner to image corner.
  const cv::Point2d centre = crop.to_iconic({319.5, 239.5});
  EXPECT_NEAR(centre.x, 111.5, 1e-12);
  EXPECT_NEAR(centre.y, 111.5, 1e-12);
  const cv::Point2d corner = crop.to_iconic({80 - 0.5, -0.5});
  EXPECT_NEAR(corner.x, -0.5, 1e-12);
  EXPECT_NEAR(corner.y, -0.5, 1e-12);
}

TEST(IconicImage, FromACircleDrawsTheScaledDiscAtTheNetworkSize) {
  const IconicConfig config{.size = 112};
  const auto result = iconic_from_circle(Circle{{319.5, 239.5}, 96}, {640, 480}, config);
  ASSERT_TRUE(result.detection.detected());
  EXPECT_EQ(result.image.rows, 112);
  EXPECT_EQ(result.image.cols, 112);
  EXPECT_EQ(result.image.type(), CV_8UC1);
  const auto measured = circle_from_mask(result.image);
  ASSERT_TRUE(measured);
  EXPECT_NEAR(measured->centre.x, 55.5, 0.01);
  EXPECT_NEAR(measured->centre.y, 55.5, 0.01);
  EXPECT_NEAR(measured->radius, 96.0 * 112 / 480, 0.01);
  EXPECT_NEAR(result.detection.iconic.radius, 96.0 * 112 / 480, 1e-12);
}

TEST(IconicImage, FromAMaskMatchesTheMasksCircle) {
  const cv::Mat mask = disc_mask({224, 224}, {60.25, 150.5}, 17.3);
  const auto result = iconic_from_mask(mask);
  ASSERT_TRUE(result.detection.detected());
  const auto again = circle_from_mask(result.image);
  ASSERT_TRUE(again);
  // Two 8-bit quantisations (mask, then iconic image) lie between `again` and the truth.
  EXPECT_NEAR(again->centre.x, 60.25, 0.03);
  EXPECT_NEAR(again->centre.y, 150.5, 0.03);
  EXPECT_NEAR(result.detection.source.radius, again->radius, 0.03);
}

TEST(IconicImage, FromABoxEqualsFromTheMaskOfTheSameDisc) {
  const cv::Point2d centre{300.0, 200.0};
  const double r = 40.0;
  const auto from_mask = iconic_from_mask(disc_mask({640, 480}, centre, r));
  const auto from_box =
      iconic_from_box(cv::Rect2d(centre.x - r, centre.y - r, 2 * r, 2 * r), {640, 480});
  ASSERT_TRUE(from_mask.detection.detected() && from_box.detection.detected());
  EXPECT_NEAR(from_box.detection.iconic.centre.x, from_mask.detection.iconic.centre.x, 0.01);
  EXPECT_NEAR(from_box.detection.iconic.centre.y, from_mask.detection.iconic.centre.y, 0.01);
  EXPECT_NEAR(from_box.detection.iconic.radius, from_mask.detection.iconic.radius, 0.01);
  cv::Mat diff;
  cv::absdiff(from_mask.image, from_box.image, diff);
  double max_diff = 0;
  cv::minMaxLoc(diff, nullptr, &max_diff);
  EXPECT_LE(max_diff, 3);  // anti-aliased edge values only
}

TEST(IconicImage, ThreeChannelsAreEqual) {
  const auto result = iconic_from_circle(Circle{{100, 90}, 30}, {224, 224}, {.channels = 3});
  ASSERT_EQ(result.image.type(), CV_8UC3);
  std::vector<cv::Mat> planes;
  cv::split(result.image, planes);
  EXPECT_EQ(cv::countNonZero(planes[0] != planes[1]), 0);
  EXPECT_EQ(cv::countNonZero(planes[0] != planes[2]), 0);
  EXPECT_GT(cv::countNonZero(planes[0]), 0);
}

TEST(IconicImage, NoDetectionIsAStateWithABlackImage) {
  const IconicConfig config;
  auto empty = iconic_from_mask(cv::Mat::zeros(224, 224, CV_8UC1), config);
  EXPECT_EQ(empty.detection.status, DetectionStatus::Empty);
  EXPECT_TRUE(all_black(empty.image));

  auto small = iconic_from_circle(Circle{{100, 100}, 0.5}, {224, 224}, config);
  EXPECT_EQ(small.detection.status, DetectionStatus::TooSmall);
  EXPECT_TRUE(all_black(small.image));

  // In the 640x480 camera image but in the 80 columns the centre crop drops.
  auto cropped_away = iconic_from_circle(Circle{{30, 240}, 20}, {640, 480}, config);
  EXPECT_EQ(cropped_away.detection.status, DetectionStatus::OutOfView);
  EXPECT_TRUE(all_black(cropped_away.image));

  auto outside = iconic_from_circle(Circle{{-50, 100}, 10}, {224, 224}, config);
  EXPECT_EQ(outside.detection.status, DetectionStatus::OutOfView);

  auto nan = iconic_from_circle(Circle{{std::nan(""), 100}, 10}, {224, 224}, config);
  EXPECT_EQ(nan.detection.status, DetectionStatus::InvalidInput);
  auto negative = iconic_from_circle(Circle{{100, 100}, -3}, {224, 224}, config);
  EXPECT_EQ(negative.detection.status, DetectionStatus::InvalidInput);
  auto bad_box = iconic_from_box(cv::Rect2d(0, 0, -5, 5), {224, 224}, config);
  EXPECT_EQ(bad_box.detection.status, DetectionStatus::InvalidInput);
  auto inf_box = iconic_from_box(cv::Rect2d(0, 0, std::numeric_limits<double>::infinity(), 5),
                                 {224, 224}, config);
  EXPECT_EQ(inf_box.detection.status, DetectionStatus::InvalidInput);
  EXPECT_TRUE(all_black(inf_box.image));
  EXPECT_STREQ(to_string(DetectionStatus::OutOfView), "out of view");
}

TEST(IconicImage, PartlyVisibleDiscIsDrawnClipped) {
  const auto result = iconic_from_circle(Circle{{-5, 100}, 20}, {224, 224});
  ASSERT_TRUE(result.detection.detected());
  EXPECT_GT(cv::countNonZero(result.image), 0);
}

TEST(IconicImage, HugeFiniteCirclesDrawNothingOrFillWithoutOverflow) {
  // Found by fuzz_controller: a finite circle far outside the image overflowed the int
  // conversion of its pixel bounds (undefined behaviour).
  cv::Mat out(32, 32, CV_8UC1);
  draw_disc(Circle{{-9.8e16, 3.0}, 5.0}, out);
  EXPECT_EQ(cv::countNonZero(out), 0);
  draw_disc(Circle{{16.0, 16.0}, 1e18}, out);
  EXPECT_EQ(cv::countNonZero(out), 32 * 32);
  draw_disc(Circle{{1e17, -1e17}, 1e15}, out);
  EXPECT_EQ(cv::countNonZero(out), 0);
}

TEST(IconicImage, RejectsInvalidConfigAndMaskType) {
  cv::Mat out;
  EXPECT_THROW(render_iconic_from_circle(Circle{{1, 1}, 1}, {10, 10}, {.size = 0}, out),
               ConfigError);
  EXPECT_THROW(render_iconic_from_circle(Circle{{1, 1}, 1}, {10, 10}, {.channels = 2}, out),
               ConfigError);
  EXPECT_THROW(render_iconic_from_circle(Circle{{1, 1}, 1}, {10, 10}, {.min_radius_px = -1}, out),
               ConfigError);
  EXPECT_THROW(render_iconic_from_mask(cv::Mat::zeros(10, 10, CV_16UC1), {}, out), ConfigError);
  try {
    render_iconic_from_circle(Circle{{1, 1}, 1}, {10, 10}, {.channels = 2}, out);
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("IconicConfig.channels = 2"), std::string::npos)
        << e.what();
  }
}

TEST(IconicImage, RenderingIntoAPreparedBufferAllocatesNothing) {
  if (!test::allocation_tracking_available()) GTEST_SKIP() << "allocation counting off (sanitizer)";
  const IconicConfig config{.size = 224, .channels = 3};
  const cv::Mat mask = disc_mask({224, 224}, {100.5, 120.25}, 30.0);
  cv::Mat out;
  render_iconic_from_mask(mask, config, out);  // warm-up: creates the buffer
  const std::uint8_t* data = out.data;
  const test::AllocationScope scope;
  Detection d;
  for (int i = 0; i < 10; ++i) {
    d = render_iconic_from_mask(mask, config, out);
    d = render_iconic_from_circle(Circle{{50.0 + i, 60}, 20}, {224, 224}, config, out);
    d = render_iconic_from_box(cv::Rect2d(10, 10, 30, 30), {224, 224}, config, out);
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_EQ(out.data, data);
  EXPECT_TRUE(d.detected());
}

TEST(IconicImage, SameInputGivesBitIdenticalImages) {
  const cv::Mat mask = disc_mask({224, 224}, {77.7, 88.8}, 12.3);
  const auto a = iconic_from_mask(mask);
  const auto b = iconic_from_mask(mask);
  EXPECT_EQ(cv::countNonZero(a.image != b.image), 0);
}

}  // namespace
}  // namespace seegrasp::vision

namespace seegrasp::vision {
namespace {
// Guards the allocation test above: the counter must see what it is meant to catch.
TEST(AllocationCounter, SeesMatAndOperatorNewAllocations) {
  if (!test::allocation_tracking_available()) GTEST_SKIP() << "allocation counting off (sanitizer)";
  const test::AllocationScope scope;
  cv::Mat m(10, 10, CV_8UC1);
  auto p = std::make_unique<int>(3);
  EXPECT_GE(scope.count(), 2u);
  EXPECT_EQ(*p + m.rows, 13);
}
}  // namespace
}  // namespace seegrasp::vision
