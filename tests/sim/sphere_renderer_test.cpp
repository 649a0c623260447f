#include "seegrasp/sim/sphere_renderer.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "allocation_tracker.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::sim {
namespace {

// Coverage-weighted second moments of a mask: centroid, and the eigenvalues of the covariance.
struct MaskShape {
  double cx, cy, area, var_major, var_minor;
};
MaskShape shape_of(const cv::Mat& mask) {
  const cv::Moments m = cv::moments(mask, false);
  MaskShape s;
  s.cx = m.m10 / m.m00;
  s.cy = m.m01 / m.m00;
  s.area = m.m00 / 255.0;
  const double a = m.mu20 / m.m00, b = m.mu11 / m.m00, c = m.mu02 / m.m00;
  const double mean = 0.5 * (a + c), dev = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  s.var_major = mean + dev;
  s.var_minor = mean - dev;
  return s;
}

// A random ball fully in view: direction within the FOV, distance 0.15-1.0 m.
Eigen::Vector3d random_ball(const PinholeCamera& cam, Rng& rng, double radius) {
  for (;;) {
    const double t = std::tan(0.5 * cam.fov_rad());
    const double z = rng.uniform(0.15, 1.0);
    const Eigen::Vector3d c(rng.uniform(-0.8, 0.8) * t * z, rng.uniform(-0.8, 0.8) * t * z, z);
    const SphereProjection p = project_sphere(cam, c, radius);
    if (p.kind == SilhouetteKind::Ellipse && p.fully_in_view && p.equal_area_radius > 2) return c;
  }
}

class SphereMask : public ::testing::TestWithParam<double> {};

TEST_P(SphereMask, CentroidAndSizeMatchTheAnalyticProjection) {
  const PinholeCamera cam({.fov_deg = GetParam(), .resolution = 224});
  Rng rng(17);
  cv::Mat mask;
  double worst_centre = 0, worst_radius = 0, worst_axes = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const double radius = rng.uniform(0.025, 0.045);
    const Eigen::Vector3d c = random_ball(cam, rng, radius);
    const SphereProjection p = render_sphere_mask(cam, c, radius, mask);
    const auto circle = vision::circle_from_mask(mask);
    ASSERT_TRUE(circle);
    worst_centre = std::max(
        worst_centre, std::hypot(circle->centre.x - p.centre.x, circle->centre.y - p.centre.y));
    worst_radius = std::max(worst_radius, std::abs(circle->radius - p.equal_area_radius));
    // The shape too: a filled ellipse's variance along an axis is (semi-axis)^2 / 4.
    const MaskShape s = shape_of(mask);
    worst_axes = std::max(worst_axes, std::abs(2 * std::sqrt(s.var_major) - p.semi_major));
    worst_axes = std::max(worst_axes, std::abs(2 * std::sqrt(s.var_minor) - p.semi_minor));
  }
  EXPECT_LE(worst_centre, 0.5);  // the requirement
  EXPECT_LE(worst_radius, 0.5);
  EXPECT_LE(worst_centre, 0.05);  // what the renderer actually achieves
  EXPECT_LE(worst_radius, 0.05);
  EXPECT_LE(worst_axes, 0.2);  // second moments of 2-px ellipses carry the 1-px ramp's variance
  std::printf("fov %.0f: max centroid error %.4f px, radius %.4f px, semi-axes %.4f px\n",
              GetParam(), worst_centre, worst_radius, worst_axes);
}

INSTANTIATE_TEST_SUITE_P(Fovs, SphereMask, ::testing::Values(60.0, 70.0, 135.0));

TEST(SphereMask, OffAxisSilhouetteIsAnEllipseCentredBeyondTheCentresProjection) {
  const PinholeCamera cam({.fov_deg = 135, .resolution = 224});
  const Eigen::Vector3d c(0.25, 0.0, 0.2);  // far off-axis with a wide lens
  const SphereProjection p = project_sphere(cam, c, 0.04);
  ASSERT_EQ(p.kind, SilhouetteKind::Ellipse);
  EXPECT_GT(p.semi_major, p.semi_minor * 1.3);
  EXPECT_NEAR(p.angle, 0.0, 1e-12);  // elongated radially (along image x here)
  EXPECT_GT(p.centre.x, p.centre_projection.x + 1.0);
  EXPECT_NEAR(p.centre.y, p.centre_projection.y, 1e-9);
}

TEST(SphereMask, AgreesPixelByPixelWithSupersampledCoverage) {
  const PinholeCamera cam({.fov_deg = 70, .resolution = 96});
  const Eigen::Vector3d c(0.05, -0.03, 0.3);
  const double radius = 0.035;
  cv::Mat mask;
  render_sphere_mask(cam, c, radius, mask);
  // Exact ray-sphere test on a 16 x 16 grid inside each pixel.
  const double cos_alpha = std::sqrt(c.squaredNorm() - radius * radius) / c.norm();
  const Eigen::Vector3d dir = c.normalized();
  double worst = 0, sum_diff = 0;
  for (int row = 0; row < 96; ++row) {
    for (int col = 0; col < 96; ++col) {
      int inside = 0;
      for (int i = 0; i < 16; ++i)
        for (int j = 0; j < 16; ++j) {
          const Eigen::Vector3d r =
              cam.ray({col - 0.5 + (j + 0.5) / 16, row - 0.5 + (i + 0.5) / 16});
          inside += r.dot(dir) >= cos_alpha;
        }
      const double diff = mask.at<std::uint8_t>(row, col) / 255.0 - inside / 256.0;
      worst = std::max(worst, std::abs(diff));
      sum_diff += diff;
    }
  }
  EXPECT_LE(worst, 0.15);  // edge pixels: linear ramp vs true area
  // Total area within a pixel (equal-area radius within 1 / (2 pi r) px): a linear ramp sampled
  // on the pixel grid aliases by up to ~1 px^2 (vision::draw_disc does the same).
  EXPECT_LE(std::abs(sum_diff), 1.0);
}

TEST(SphereMask, NotVisibleCasesGiveNoDetection) {
  const PinholeCamera cam;
  cv::Mat mask, iconic;
  // Behind the camera.
  SphereProjection p = render_sphere_mask(cam, {0, 0, -1}, 0.04, mask);
  EXPECT_EQ(p.kind, SilhouetteKind::Behind);
  EXPECT_EQ(cv::countNonZero(mask), 0);
  EXPECT_EQ(vision::render_iconic_from_mask(mask, {}, iconic).status,
            vision::DetectionStatus::Empty);
  // In front but outside the FOV.
  p = render_sphere_mask(cam, {2, 0, 0.5}, 0.04, mask);
  EXPECT_FALSE(p.in_view);
  EXPECT_EQ(cv::countNonZero(mask), 0);
  // Far away, centred on pixel (100, 100): a speck below the iconic minimum radius.
  const double z = 20, xy = (100 - 111.5) * z / cam.focal_px();
  p = render_sphere_mask(cam, {xy, xy, z}, 0.025, mask);
  EXPECT_GT(cv::countNonZero(mask), 0);
  EXPECT_EQ(vision::render_iconic_from_mask(mask, {}, iconic).status,
            vision::DetectionStatus::TooSmall);
  // Farther still it falls between pixel centres: an empty mask.
  render_sphere_mask(cam, {0, 0, 100}, 0.025, mask);
  EXPECT_EQ(vision::render_iconic_from_mask(mask, {}, iconic).status,
            vision::DetectionStatus::Empty);
}

TEST(SphereMask, CameraInsideOrBesideTheBallStaysFinite) {
  const PinholeCamera cam;
  cv::Mat mask;
  SphereProjection p = render_sphere_mask(cam, {0, 0, 0.01}, 0.04, mask);
  EXPECT_EQ(p.kind, SilhouetteKind::Inside);
  EXPECT_EQ(cv::countNonZero(mask == 255), 224 * 224);
  p = render_sphere_mask(cam, {0.05, 0, 0.02}, 0.04, mask);  // cut by the camera plane
  EXPECT_EQ(p.kind, SilhouetteKind::Unbounded);
  EXPECT_GT(cv::countNonZero(mask), 0);
  const auto c = vision::circle_from_mask(mask);
  ASSERT_TRUE(c);
  EXPECT_GT(c->centre.x, 111.5);  // the ball is to the right
}

TEST(SphereMask, RendersIntoAPreparedMaskWithoutAllocating) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "sanitizer build";
  const PinholeCamera cam;
  cv::Mat mask, iconic;
  render_sphere_mask(cam, {0.02, 0.01, 0.2}, 0.04, mask);
  vision::render_iconic_from_mask(mask, {}, iconic);
  const seegrasp::test::AllocationScope scope;
  for (int i = 0; i < 20; ++i) {
    render_sphere_mask(cam, {0.02, 0.001 * i, 0.2}, 0.04, mask);
    vision::render_iconic_from_mask(mask, {}, iconic);
  }
  EXPECT_EQ(scope.count(), 0u);
}

TEST(SphereMask, RejectsBadBalls) {
  const PinholeCamera cam;
  cv::Mat mask;
  try {
    render_sphere_mask(cam, {0, 0, 1}, -0.04, mask);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ball radius = -0.04"), std::string::npos) << e.what();
  }
  EXPECT_THROW(project_sphere(cam, {0, 0, 1}, 0.0), ConfigError);
  EXPECT_THROW(project_sphere(cam, {0, std::nan(""), 1}, 0.04), ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
