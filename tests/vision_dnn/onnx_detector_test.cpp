#include "seegrasp/vision_dnn/onnx_detector.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <string>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

// The fixtures are made by tools/make_onnx_fixture.py (a hand-set network that finds red and
// blue patches; see its docstring): 64 x 64 input, 8 x 8 cells, classes 0 = red, 1 = blue.
namespace seegrasp::vision_dnn {
namespace {

namespace fs = std::filesystem;

fs::path fixture(const std::string& name) {
  return fs::path(SEEGRASP_SOURCE_DIR) / "tests" / "vision_dnn" / "fixtures" / name;
}

// Score threshold 0.3: above the fixture's weak boxes on a blob's rim.
OnnxDetectorConfig config_for(const char* layout) {
  return {.model = fixture(std::string("tiny_") + layout + ".onnx"),
          .input_size = 64,
          .score_threshold = 0.3};
}

cv::Mat read_floats(const fs::path& path, std::vector<int> shape) {
  const std::string bytes = read_file(path, 1 << 20);
  cv::Mat m(static_cast<int>(shape.size()), shape.data(), CV_32F);
  EXPECT_EQ(bytes.size(), m.total() * sizeof(float)) << path;
  std::memcpy(m.data, bytes.data(), std::min(bytes.size(), m.total() * sizeof(float)));
  return m;
}

// A 200 x 120 BGR picture (wider than tall: the letterbox pads top and bottom) with a red square
// and a blue rectangle whose boxes the test knows.
const cv::Rect kRed(20, 22, 65, 65);
const cv::Rect kBlue(118, 30, 60, 50);
cv::Mat picture() {
  cv::Mat image(120, 200, CV_8UC3, cv::Scalar(115, 115, 115));
  cv::rectangle(image, kRed, cv::Scalar(25, 25, 230), cv::FILLED);
  cv::rectangle(image, kBlue, cv::Scalar(230, 40, 25), cv::FILLED);
  return image;
}

cv::Point2d centre(const cv::Rect2d& b) { return {b.x + b.width / 2, b.y + b.height / 2}; }
// A box covering pixels x..x+w-1 spans [x - 0.5, x + w - 0.5] (vision/circle.hpp).
cv::Point2d centre(const cv::Rect& b) {
  return {b.x - 0.5 + b.width / 2.0, b.y - 0.5 + b.height / 2.0};
}

class OnnxDetectorLayout : public ::testing::TestWithParam<const char*> {};

TEST_P(OnnxDetectorLayout, OutputMatchesTorchOnTheExportersInput) {
  OnnxDetector d(config_for(GetParam()));
  const bool v5 = std::string(GetParam()) == "yolov5";
  EXPECT_EQ(d.layout(), v5 ? YoloLayout::V5 : YoloLayout::V8);
  EXPECT_EQ(d.classes(), 2);
  const cv::Mat input = read_floats(fixture("tiny_input.f32"), {1, 3, 64, 64});
  const std::vector<int> shape = v5 ? std::vector<int>{1, 64, 7} : std::vector<int>{1, 6, 64};
  const cv::Mat expected =
      read_floats(fixture(std::string("tiny_") + GetParam() + "_output.f32"), shape);
  const cv::Mat out = d.forward(input);
  ASSERT_EQ(out.total(), expected.total());
  const cv::Mat a(1, static_cast<int>(out.total()), CV_32F, out.data);
  const cv::Mat b(1, static_cast<int>(expected.total()), CV_32F, expected.data);
  EXPECT_LE(cv::norm(a, b, cv::NORM_INF), 1e-4);
}

TEST_P(OnnxDetectorLayout, FindsEachClassWhereItIsInANonSquareImage) {
  const cv::Mat image = picture();
  for (int cls : {0, 1}) {
    OnnxDetectorConfig c = config_for(GetParam());
    c.class_id = cls;
    OnnxDetector d(c);
    const vision::DetectorResult r = d.detect({.image = image});
    ASSERT_TRUE(r.found()) << cls;
    EXPECT_EQ(r.kind, vision::DetectionKind::Box);
    EXPECT_EQ(r.class_id, cls);
    const cv::Rect truth = cls == 0 ? kRed : kBlue;
    // The fixture's box is the blob's centroid and equal-area square, in input px (scale
    // 64 / 200 = 0.32 image px per input px): within about one input px of the truth.
    EXPECT_LE(cv::norm(centre(r.box) - centre(truth)), 4.0) << cls;
    EXPECT_NEAR(std::sqrt(r.box.area()), std::sqrt(truth.area()), 6.0) << cls;
  }
}

TEST_P(OnnxDetectorLayout, NmsLeavesOneBoxPerObjectAndHonoursTheThreshold) {
  // Every cell around a blob reports a box for it: without suppression (IoU threshold 1) there
  // are many, with NMS one per object.
  OnnxDetectorConfig keep_all = config_for(GetParam());
  keep_all.nms_threshold = 1.0;
  EXPECT_GT(OnnxDetector(keep_all).detect_all(picture(), vision::ChannelOrder::Bgr).size(), 4u);
  OnnxDetector d(config_for(GetParam()));
  const std::vector<BoxDetection> all = d.detect_all(picture(), vision::ChannelOrder::Bgr);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_GE(all[0].score, all[1].score);
  EXPECT_NE(all[0].class_id, all[1].class_id);
  // The same picture in RGB order, told so: the same boxes.
  cv::Mat rgb;
  cv::cvtColor(picture(), rgb, cv::COLOR_BGR2RGB);
  const std::vector<BoxDetection> same = d.detect_all(rgb, vision::ChannelOrder::Rgb);
  ASSERT_EQ(same.size(), 2u);
  EXPECT_NEAR(same[0].box.x, all[0].box.x, 1e-3);
  OnnxDetectorConfig strict = config_for(GetParam());
  strict.score_threshold = 0.9999;
  OnnxDetector none(strict);
  EXPECT_FALSE(none.detect({.image = picture()}).found());
  // A grey picture has nothing in it.
  const cv::Mat grey(80, 80, CV_8UC3, cv::Scalar::all(120));
  EXPECT_TRUE(d.detect_all(grey, vision::ChannelOrder::Bgr).empty());
}

TEST_P(OnnxDetectorLayout, TracksTheBoxNearestThePreviousDetection) {
  OnnxDetectorConfig c = config_for(GetParam());
  OnnxDetector d(c);
  cv::Mat image = picture();
  const vision::DetectorResult first = d.detect({.image = image});
  ASSERT_TRUE(first.found());
  // Now only the other object is visible, then both again: the tracker stays on the other one.
  cv::Mat only_other = image.clone();
  only_other(first.class_id == 0 ? kRed : kBlue).setTo(cv::Scalar(115, 115, 115));
  const vision::DetectorResult second = d.detect({.image = only_other});
  ASSERT_TRUE(second.found());
  EXPECT_NE(second.class_id, first.class_id);
  EXPECT_EQ(d.detect({.image = image}).class_id, second.class_id);
  d.reset();
  EXPECT_EQ(d.detect({.image = image}).class_id, first.class_id);
}

INSTANTIATE_TEST_SUITE_P(Layouts, OnnxDetectorLayout, ::testing::Values("yolov5", "yolov8"));

TEST(OnnxDetector, RefusesMissingCorruptAndUnknownModels) {
  EXPECT_THROW(OnnxDetector({.model = fixture("missing.onnx"), .input_size = 64}), FileError);
  const fs::path junk = fs::path(testing::TempDir()) / "junk.onnx";
  std::ofstream(junk) << "not a protobuf at all";
  try {
    OnnxDetector({.model = junk, .input_size = 64});
    ADD_FAILURE() << "junk accepted";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("junk.onnx"), std::string::npos) << e.what();
  }
  // A truncated copy of a good model.
  const std::string good = read_file(fixture("tiny_yolov5.onnx"), 1 << 20);
  const fs::path cut = fs::path(testing::TempDir()) / "cut.onnx";
  std::ofstream(cut, std::ios::binary) << good.substr(0, good.size() / 2);
  EXPECT_THROW(OnnxDetector({.model = cut, .input_size = 64}), FormatError);
  // The wrong input size for a static model.
  EXPECT_THROW(OnnxDetector({.model = fixture("tiny_yolov5.onnx"), .input_size = 96}), FormatError);
  EXPECT_THROW(
      OnnxDetector({.model = fixture("tiny_yolov5.onnx"), .input_size = 64, .class_id = 2}),
      ConfigError);
  EXPECT_THROW(
      OnnxDetector(
          {.model = fixture("tiny_yolov5.onnx"), .input_size = 64, .score_threshold = 2.0}),
      ConfigError);
  OnnxDetector d(config_for("yolov8"));
  EXPECT_THROW(d.detect({.image = cv::Mat()}), ConfigError);
  EXPECT_THROW(d.detect({.image = cv::Mat(10, 10, CV_8UC1)}), ConfigError);
}

}  // namespace
}  // namespace seegrasp::vision_dnn
