#include "seegrasp/vision/hsv_detector.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "seegrasp/core/error.hpp"
#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/image_io.hpp"

// Real photos from Debian's opencv-doc (tools/install_deps.sh ci installs it): pixels nobody here
// drew. smarties.png: sugar-coated chocolates of six colours on white, three of them blue;
// apple.jpg: a red apple filling the frame, with bright highlights.
namespace seegrasp::vision {
namespace {

namespace fs = std::filesystem;

cv::Mat photo(const char* name) {
  const fs::path path = fs::path("/usr/share/doc/opencv-doc/examples/data") / name;
  if (!fs::exists(path)) {
    ADD_FAILURE() << path << " is missing: install Debian's opencv-doc (tools/install_deps.sh ci)";
    return {};
  }
  return read_image_bgr(path);
}

// The three blue sweets' centres in smarties.png (px), measured once by hand-checked
// segmentation; each has a radius of about 26 px.
const cv::Point2d kBlue[3] = {{377, 81}, {349, 236}, {295, 318}};

TEST(HsvRangeFromSample, PicksARangeThatSegmentsTheSampledSweetAndItsTwins) {
  const cv::Mat image = photo("smarties.png");
  ASSERT_FALSE(image.empty());
  // A square well inside the middle blue sweet.
  const HsvRange range = hsv_range_from_sample(image, cv::Rect(339, 226, 20, 20));
  EXPECT_GE(range.hue_min, 95);
  EXPECT_LE(range.hue_max, 130);
  EXPECT_LT(range.hue_min, range.hue_max);
  // The three blue sweets and nothing else of their size (their shadows on the paper are tinted
  // blue: a few patches of 20-40 px fall in the range too).
  const Segmentation s = segment_color(image, {.range = range, .min_area_px = 200});
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.blobs, 3) << format_hsv_range(range);
  // Red wraps around hue 0: a sample on a red sweet gives a wrapping or a low range.
  const HsvRange red = hsv_range_from_sample(image, cv::Rect(275, 204, 20, 20));
  const Segmentation r = segment_color(image, {.range = red, .min_area_px = 200});
  EXPECT_GE(r.blobs, 4) << format_hsv_range(red);
  // White paper has no colour to learn.
  EXPECT_THROW(hsv_range_from_sample(image, cv::Rect(50, 50, 30, 30)), ConfigError);
  EXPECT_THROW(hsv_range_from_sample(image, cv::Rect(5000, 0, 10, 10)), ConfigError);
}

TEST(HsvDetector, TracksTheSweetNearestThePreviousDetection) {
  const cv::Mat image = photo("smarties.png");
  ASSERT_FALSE(image.empty());
  HsvDetector detector({.segmentation = {.range = parse_hsv_range("100,125,120,60", "t"),
                                         .fill_holes = true,
                                         .convex_hull = true}});
  // The first frame: the largest blue blob. Then a frame in which only the lower-left blue
  // sweet is visible moves the track there, and it stays there when all three are back.
  const DetectorResult first = detector.detect({.image = image});
  ASSERT_TRUE(first.found());
  const auto c0 = first.circle();
  ASSERT_TRUE(c0);
  EXPECT_LE(cv::norm(c0->centre - kBlue[0]), 3.0);  // the largest of the three
  EXPECT_NEAR(c0->radius, 26.5, 2.5);
  cv::Mat only = image.clone();
  for (int i : {0, 1}) cv::circle(only, kBlue[i], 34, cv::Scalar(255, 255, 255), cv::FILLED);
  const auto c1 = detector.detect({.image = only}).circle();
  ASSERT_TRUE(c1);
  EXPECT_LE(cv::norm(c1->centre - kBlue[2]), 3.0);
  const auto c2 = detector.detect({.image = image}).circle();
  ASSERT_TRUE(c2);
  EXPECT_LE(cv::norm(c2->centre - kBlue[2]), 3.0);
  detector.reset();
  const auto c3 = detector.detect({.image = image}).circle();
  ASSERT_TRUE(c3);
  EXPECT_LE(cv::norm(c3->centre - kBlue[0]), 3.0);
  EXPECT_EQ(detector.describe(), "hsv:100,125,120,60");
}

TEST(HsvDetector, FillsTheHolesHighlightsPunchIntoTheApple) {
  const cv::Mat image = photo("apple.jpg");
  ASSERT_FALSE(image.empty());
  // Red-orange with a saturation floor: the highlights (S ~ 100) fall outside it.
  const HsvRange range = parse_hsv_range("170,22,150,60", "t");
  const Segmentation raw = segment_color(image, {.range = range, .fill_holes = false});
  const Segmentation filled = segment_color(image, {.range = range, .fill_holes = true});
  const Segmentation hull =
      segment_color(image, {.range = range, .fill_holes = true, .convex_hull = true});
  ASSERT_TRUE(raw.found && filled.found && hull.found);
  const int raw_px = cv::countNonZero(raw.mask), filled_px = cv::countNonZero(filled.mask);
  const int hull_px = cv::countNonZero(hull.mask);
  EXPECT_GT(filled_px, raw_px + 500);  // the highlights were holes
  EXPECT_GE(hull_px, filled_px);
  // The apple covers most of the middle of the frame; its equal-area circle is large.
  const auto c = circle_from_mask(hull.mask, MaskEncoding::Binary);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->centre.x, 256, 30);
  EXPECT_NEAR(c->centre.y, 256, 40);
  EXPECT_GT(c->radius, 150);
}

TEST(HsvDetector, RefusesImagesItCannotRead) {
  HsvDetector d({});
  EXPECT_THROW(d.detect({}), ConfigError);
  EXPECT_THROW(d.detect({.image = cv::Mat(8, 8, CV_8UC1, cv::Scalar(0))}), ConfigError);
  const cv::Mat grey(40, 40, CV_8UC3, cv::Scalar::all(128));
  HsvDetector orange({.segmentation = {.range = parse_hsv_range("5,25,120,60", "t")}});
  const DetectorResult r = orange.detect({.image = grey});
  EXPECT_FALSE(r.found());
  EXPECT_FALSE(r.circle());
}

TEST(HsvRangeText, ParsesFormatsAndRejects) {
  const HsvRange r = parse_hsv_range("170,10,100,50", "--detector");
  EXPECT_EQ(r.hue_min, 170);
  EXPECT_EQ(r.hue_max, 10);
  EXPECT_EQ(r.saturation_min, 100);
  EXPECT_EQ(r.value_min, 50);
  EXPECT_EQ(r.saturation_max, 255);
  EXPECT_EQ(format_hsv_range(r), "170,10,100,50");
  for (const char* bad :
       {"", "1,2,3", "1,2,3,4,5", "180,10,1,1", "1,2,300,1", "a,2,3,4", "1,,3,4"}) {
    try {
      parse_hsv_range(bad, "--detector");
      ADD_FAILURE() << bad << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("--detector"), std::string::npos);
    }
  }
}

TEST(ExactMaskDetector, ReportsTheSimulatorsMaskAndRefusesFramesWithout) {
  cv::Mat mask(50, 60, CV_8UC1, cv::Scalar(0));
  cv::circle(mask, {30, 20}, 8, cv::Scalar(255), cv::FILLED);
  ExactMaskDetector d;
  const DetectorResult r = d.detect({.exact_mask = mask});
  ASSERT_TRUE(r.found());
  EXPECT_EQ(r.encoding, MaskEncoding::Coverage);
  const auto c = r.circle();
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->centre.x, 30, 0.1);
  EXPECT_NEAR(c->centre.y, 20, 0.1);
  EXPECT_FALSE(d.detect({.exact_mask = cv::Mat(50, 60, CV_8UC1, cv::Scalar(0))}).found());
  EXPECT_THROW(d.detect({.image = cv::Mat(10, 10, CV_8UC3)}), ConfigError);
}

}  // namespace
}  // namespace seegrasp::vision
