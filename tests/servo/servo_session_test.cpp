#include "seegrasp/servo/servo_session.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "../control/fake_policy.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/servo/annotation.hpp"
#include "seegrasp/vision/hsv_detector.hpp"
#include "seegrasp/vision/image_io.hpp"
#include "seegrasp/vision/target_image.hpp"

// The servo pipeline on real photos (Debian's opencv-doc, installed by tools/install_deps.sh
// ci), with the network replaced by an image-based proportional law on the controller's own
// iconic input: it moves toward the disc's offset from the image centre and forward until the
// disc has the target's size. So the test checks what servo adds -- the real detector, the
// observation, the limiter, settling, the picture -- with a policy whose answer it knows.
namespace seegrasp::servo {
namespace {

namespace fs = std::filesystem;
using control::testing::FakePolicy;
using control::testing::raw_for;

constexpr int kSize = 96;

cv::Mat photo(const char* name) {
  const fs::path path = fs::path("/usr/share/doc/opencv-doc/examples/data") / name;
  if (!fs::exists(path)) {
    ADD_FAILURE() << path << " is missing: install Debian's opencv-doc (tools/install_deps.sh ci)";
    return {};
  }
  return vision::read_image_bgr(path);
}

// Proportional servo on the iconic image: 1.5 (m/s per image side) toward the disc, 2 (m/s per
// unit of radius fraction) forward; the width opens with the remaining size error.
std::unique_ptr<control::Policy> proportional_policy() {
  return std::make_unique<FakePolicy>(kSize, 1, [](const cv::Mat& iconic) {
    const auto c = vision::circle_from_mask(iconic);
    if (!c) return raw_for(0, 0, 0, 1);
    const double centre = (kSize - 1) / 2.0;
    const double target = vision::TargetImageConfig{}.radius_fraction;
    const double size_error = target - c->radius / kSize;
    return raw_for(1.5 * (c->centre.x - centre) / kSize, 1.5 * (c->centre.y - centre) / kSize,
                   2.0 * size_error, std::clamp(4.0 * std::abs(size_error), 0.0, 1.0));
  });
}

ServoSession session_for(const vision::HsvRange& range) {
  control::ControllerConfig cc;
  cc.object_width = 0.02;
  return ServoSession(control::Controller(proportional_policy(), cc),
                      std::make_unique<vision::HsvDetector>(vision::HsvDetectorConfig{
                          .segmentation = {.range = range, .convex_hull = true}}));
}

// The middle blue sweet of smarties.png (centre ~ (349, 236), radius ~ 26 px).
const cv::Rect kBlueSample(339, 226, 20, 20);

TEST(ServoSession, TheSettledCommandPointsAtTheTrackedSweet) {
  const cv::Mat image = photo("smarties.png");
  ASSERT_FALSE(image.empty());
  ServoSession s = session_for(vision::hsv_range_from_sample(image, kBlueSample));
  s.detector().track_from({349, 236});
  ServoFrame f = s.process(image, 0.04);
  ASSERT_TRUE(f.circle);
  EXPECT_LE(cv::norm(f.circle->centre - cv::Point2d(349, 236)), 4.0);
  EXPECT_EQ(f.command.status, control::Status::Approaching);
  const double first = f.command.camera_linear_velocity.norm();
  s.settle(f);
  ASSERT_TRUE(f.steady);
  EXPECT_LT(f.settle_ticks, 500);
  const Eigen::Vector3d v = f.steady->camera_linear_velocity;
  const cv::Point2d offset =
      f.circle->centre - cv::Point2d((image.cols - 1) / 2.0, (image.rows - 1) / 2.0);
  const double angle = std::acos((v.x() * offset.x + v.y() * offset.y) /
                                 (std::hypot(v.x(), v.y()) * cv::norm(offset)));
  EXPECT_LT(angle * 180 / std::numbers::pi, 5.0);  // toward the sweet in the image plane
  EXPECT_GT(v.z(), 0.05);                          // and forward: it is far smaller than the target
  EXPECT_EQ(f.steady->status, control::Status::Approaching);
  // From rest the first tick is only the limiter's first step.
  EXPECT_LT(first, 0.5 * v.norm());
  // The controller's own input shows the sweet where the photo has it (centre crop, scaled).
  const auto input = vision::circle_from_mask(f.input);
  ASSERT_TRUE(input);
  EXPECT_GT(input->centre.x, (kSize - 1) / 2.0 + 20);
}

TEST(ServoSession, ACropWithTheSweetAtTheTargetSizeStopsAndCloses) {
  const cv::Mat image = photo("smarties.png");
  ASSERT_FALSE(image.empty());
  const vision::HsvRange range = vision::hsv_range_from_sample(image, kBlueSample);
  // Measure the sweet, then cut the square around it whose side makes its radius the target's.
  ServoSession probe = session_for(range);
  probe.detector().track_from({349, 236});
  const ServoFrame first = probe.process(image, 0.04);
  ASSERT_TRUE(first.circle);
  const double fraction = vision::TargetImageConfig{}.radius_fraction;
  const auto crop_at = [&](double scale) {
    const double side = first.circle->radius / fraction * scale;
    const cv::Rect r(static_cast<int>(std::lround(first.circle->centre.x + 0.5 - side / 2)),
                     static_cast<int>(std::lround(first.circle->centre.y + 0.5 - side / 2)),
                     static_cast<int>(std::lround(side)), static_cast<int>(std::lround(side)));
    return image(r & cv::Rect(0, 0, image.cols, image.rows)).clone();
  };
  ServoSession s = session_for(range);
  ServoFrame f = s.process(crop_at(1.0), 0.04);
  s.settle(f);
  ASSERT_TRUE(f.steady);
  EXPECT_EQ(f.steady->status, control::Status::Converged) << f.steady->reason;
  EXPECT_LT(f.steady->camera_linear_velocity.norm(), 1e-9);
  EXPECT_NEAR(f.steady->gripper_width, 0.02, 1e-9);  // closed to the object's width
  // Farther (the sweet smaller in a wider crop): forward; nearer: back.
  for (const auto& [scale, sign] : {std::pair{1.4, 1.0}, std::pair{0.75, -1.0}}) {
    ServoSession t = session_for(range);
    ServoFrame g = t.process(crop_at(scale), 0.04);
    t.settle(g);
    ASSERT_TRUE(g.steady);
    EXPECT_EQ(g.steady->status, control::Status::Approaching) << scale;
    EXPECT_GT(sign * g.steady->camera_linear_velocity.z(), 0.02) << scale;
  }
}

TEST(ServoSession, NoDetectionStopsAndTheAnnotationHasTheLayout) {
  const cv::Mat image = photo("apple.jpg");
  ASSERT_FALSE(image.empty());
  // A green range: nothing of the red apple is in it.
  ServoSession s = session_for(vision::parse_hsv_range("50,70,120,60", "t"));
  ServoFrame f = s.process(image, 0.04);
  EXPECT_FALSE(f.circle);
  EXPECT_EQ(f.command.status, control::Status::NoTarget);
  s.settle(f);
  EXPECT_EQ(f.steady->status, control::Status::NoTarget);
  EXPECT_EQ(f.steady->camera_linear_velocity.norm(), 0.0);
  const cv::Mat target = vision::target_image({.size = kSize, .channels = 1});
  const cv::Mat picture = annotate(image, f, target, 0.25);
  EXPECT_EQ(picture.rows, image.rows);
  EXPECT_EQ(picture.cols, image.cols + image.rows / 2);
  EXPECT_EQ(picture.type(), CV_8UC3);
  // The target panel at the lower right holds the target disc: white at its centre.
  const cv::Vec3b mid = picture.at<cv::Vec3b>(image.rows * 3 / 4, image.cols + image.rows / 4);
  EXPECT_EQ(mid, cv::Vec3b(255, 255, 255));
  EXPECT_THROW(s.process(cv::Mat(), 0.04), ConfigError);
  EXPECT_THROW(ServoSession(control::Controller(proportional_policy()), nullptr), ConfigError);
}

}  // namespace
}  // namespace seegrasp::servo
