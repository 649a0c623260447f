#include "seegrasp/expert/detection_noise.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "seegrasp/core/error.hpp"
#include "seegrasp/vision/circle.hpp"

namespace seegrasp::expert {
namespace {

const sim::PinholeCamera& camera() {
  static const sim::PinholeCamera c({.fov_deg = 70.0, .resolution = 96});
  return c;
}

const vision::IconicConfig kImage{.size = 96, .channels = 1};
const Eigen::Vector3d kBall(0.02, -0.01, 0.2);
constexpr double kRadius = 0.03;

vision::Detection exact_detection(cv::Mat& out) {
  cv::Mat mask;
  sim::render_sphere_mask(camera(), kBall, kRadius, mask);
  return vision::render_iconic_from_mask(mask, kImage, out);
}

TEST(DetectionNoise, WithoutNoiseIsTheExactSilhouetteAndDrawsNothing) {
  cv::Mat expected, mask, out;
  exact_detection(expected);
  Rng rng(1);
  const Rng::State before = rng.state();
  AppliedNoise applied;
  const vision::Detection d = render_detection(camera(), kBall, kRadius,
                                               DetectionNoiseConfig::none(), rng, kImage, mask,
                                               out, &applied);
  EXPECT_TRUE(d.detected());
  EXPECT_FALSE(applied.jitter || applied.occlusion || applied.box);
  EXPECT_EQ(cv::norm(out, expected, cv::NORM_INF), 0.0);
  const Rng::State after = rng.state();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(before.s[i], after.s[i]);
}

TEST(DetectionNoise, JitterMovesTheDiscByAboutItsStandardDeviation) {
  cv::Mat exact;
  const vision::Detection e = exact_detection(exact);
  DetectionNoiseConfig noise = DetectionNoiseConfig::none();
  noise.jitter_probability = 1.0;
  noise.jitter_centre = 0.01;  // ~1 px at 96 px
  noise.jitter_radius = 0.02;
  Rng rng(7);
  cv::Mat mask, out;
  double sum_sq = 0, radius_sq = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const vision::Detection d =
        render_detection(camera(), kBall, kRadius, noise, rng, kImage, mask, out);
    ASSERT_TRUE(d.detected());
    const cv::Point2d shift = d.iconic.centre - e.iconic.centre;
    sum_sq += shift.dot(shift) / 2.0;
    radius_sq += std::pow(d.iconic.radius / e.iconic.radius - 1.0, 2);
  }
  // The shift is applied across the view at the ball's depth: in pixels its standard deviation
  // is jitter_centre * side (plus the small parallax of an off-axis ball).
  EXPECT_NEAR(std::sqrt(sum_sq / n), noise.jitter_centre * 96, 0.25 * noise.jitter_centre * 96);
  EXPECT_NEAR(std::sqrt(radius_sq / n), noise.jitter_radius, 0.3 * noise.jitter_radius);
}

TEST(DetectionNoise, FingerOcclusionCutsTheDiscFromTheTopOrBottomOnly) {
  cv::Mat exact;
  const vision::Detection e = exact_detection(exact);
  DetectionNoiseConfig noise = DetectionNoiseConfig::none();
  noise.occlusion_probability = 1.0;
  noise.occlusion_max_fraction = 0.4;
  Rng rng(3);
  cv::Mat mask, out;
  int up = 0, down = 0;
  for (int i = 0; i < 100; ++i) {
    AppliedNoise applied;
    const vision::Detection d =
        render_detection(camera(), kBall, kRadius, noise, rng, kImage, mask, out, &applied);
    ASSERT_TRUE(applied.occlusion);
    ASSERT_TRUE(d.detected());
    EXPECT_LE(d.iconic.radius, e.iconic.radius + 1e-9);  // area only ever lost
    EXPECT_NEAR(d.iconic.centre.x, e.iconic.centre.x, 0.05);  // the cut is horizontal
    if (d.iconic.centre.y > e.iconic.centre.y + 0.05) ++down;  // top cut: centroid moves down
    if (d.iconic.centre.y < e.iconic.centre.y - 0.05) ++up;
  }
  EXPECT_GT(up, 20);
  EXPECT_GT(down, 20);
}

TEST(DetectionNoise, ABoxWithoutJitterGivesTheSameDiscAsTheMask) {
  cv::Mat exact;
  const vision::Detection e = exact_detection(exact);
  DetectionNoiseConfig noise = DetectionNoiseConfig::none();
  noise.box_probability = 1.0;
  noise.box_jitter = 0.0;
  Rng rng(5);
  cv::Mat mask, out;
  AppliedNoise applied;
  const vision::Detection d =
      render_detection(camera(), kBall, kRadius, noise, rng, kImage, mask, out, &applied);
  ASSERT_TRUE(applied.box);
  // sqrt(w h) / 2 of the ellipse's box is its equal-area radius; the mask's is measured from
  // anti-aliased pixels: they agree to a fraction of a pixel.
  EXPECT_NEAR(d.iconic.centre.x, e.iconic.centre.x, 0.1);
  EXPECT_NEAR(d.iconic.centre.y, e.iconic.centre.y, 0.1);
  EXPECT_NEAR(d.iconic.radius, e.iconic.radius, 0.1);
}

TEST(DetectionNoise, TheSameRngStateGivesTheSameImage) {
  const DetectionNoiseConfig noise;  // defaults: every kind
  Rng a(42), b(42);
  cv::Mat mask, out_a, out_b;
  for (int i = 0; i < 50; ++i) {
    render_detection(camera(), kBall, kRadius, noise, a, kImage, mask, out_a);
    render_detection(camera(), kBall, kRadius, noise, b, kImage, mask, out_b);
    ASSERT_EQ(cv::norm(out_a, out_b, cv::NORM_INF), 0.0);
  }
}

TEST(DetectionNoise, RejectsBadConfigsAndInputs) {
  DetectionNoiseConfig bad;
  bad.jitter_probability = 1.5;
  EXPECT_THROW(bad.validate(), ConfigError);
  bad = DetectionNoiseConfig{};
  bad.occlusion_max_fraction = 1.0;
  EXPECT_THROW(bad.validate(), ConfigError);
  bad = DetectionNoiseConfig{};
  bad.box_jitter = NAN;
  EXPECT_THROW(bad.validate(), ConfigError);
  EXPECT_NO_THROW(DetectionNoiseConfig{}.validate());
  EXPECT_FALSE(DetectionNoiseConfig::none().any());
  Rng rng;
  cv::Mat mask, out;
  EXPECT_THROW(render_detection(camera(), Eigen::Vector3d(0, NAN, 0.2), kRadius,
                                DetectionNoiseConfig{}, rng, kImage, mask, out),
               ConfigError);
  EXPECT_THROW(render_detection(camera(), kBall, 0.0, DetectionNoiseConfig{}, rng, kImage, mask,
                                out),
               ConfigError);
}

}  // namespace
}  // namespace seegrasp::expert
