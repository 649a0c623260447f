#include "seegrasp/sim/color_camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/appearance.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/hsv_detector.hpp"

namespace seegrasp::sim {
namespace {

const PinholeCamera& camera() {
  static const PinholeCamera c({.fov_deg = 70.0, .resolution = 96});
  return c;
}

// Looking straight down from `height` above a point beside the ball (the camera's x along base
// x, y along base -y: the Panda's start orientation).
Eigen::Isometry3d looking_down(const Eigen::Vector3d& at, double height) {
  return camera_pose_looking_along(at + Eigen::Vector3d(0, 0, height), {0, 0, -1}, {0, -1, 0});
}

// A red ball on a plain grey table, no sensor effects: geometry only.
ColorScene plain_scene(const Eigen::Vector3d& ball, double radius) {
  ColorScene s;
  s.table_look.pattern = TableLook::Pattern::Plain;
  s.table_look.material.albedo = {0.3, 0.3, 0.3};
  s.sensor = {.supersampling = 4};
  VisibleBody b;
  b.half_extents.setConstant(radius);
  b.base_T_body.translation() = ball;
  b.material.albedo = albedo_from_hsv(5.0, 0.9, 0.85);
  s.bodies.push_back(b);
  return s;
}

TEST(ColorCamera, TheBallsPixelsAreWhereItsExactSilhouetteIs) {
  const double r = 0.03;
  const Eigen::Vector3d ball(0.45, 0.02, r);
  const Eigen::Isometry3d pose = looking_down(ball + Eigen::Vector3d(0.025, 0.01, 0), 0.2);
  ColorScene scene = plain_scene(ball, r);
  scene.light.ambient = 0.6;  // a well-lit ball: every pixel of it is saturated red
  ColorRenderer renderer;
  Rng rng(1);
  cv::Mat image;
  renderer.render(camera(), pose, scene, rng, image);
  ASSERT_EQ(image.type(), CV_8UC3);
  ASSERT_EQ(image.rows, 96);
  cv::Mat exact;
  render_sphere_mask(camera(), pose.inverse() * ball, r, exact);
  const auto truth = vision::circle_from_mask(exact);
  ASSERT_TRUE(truth);
  // Red against grey: saturation alone separates them.
  cv::Mat hsv, red;
  cv::cvtColor(image, hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(0, 120, 20), cv::Scalar(179, 255, 255), red);
  const auto seen = vision::circle_from_mask(red, vision::MaskEncoding::Binary);
  ASSERT_TRUE(seen);
  EXPECT_NEAR(seen->centre.x, truth->centre.x, 0.3);
  EXPECT_NEAR(seen->centre.y, truth->centre.y, 0.3);
  EXPECT_NEAR(seen->radius, truth->radius, 0.5);
  // The table is grey, unsaturated, everywhere else (no shadow reaches the corners).
  const cv::Vec3b corner = image.at<cv::Vec3b>(2, 2);
  EXPECT_LE(std::abs(corner[0] - corner[2]), 2);
}

TEST(ColorCamera, TheBallCastsAShadowAwayFromTheLight) {
  const double r = 0.03;
  const Eigen::Vector3d ball(0.45, 0.0, r);
  const Eigen::Isometry3d pose = looking_down(ball, 0.25);
  ColorScene scene = plain_scene(ball, r);
  scene.light.base_to_light = {1.0, 0.0, 1.0};  // 45 deg up toward base +x
  ColorRenderer renderer;
  Rng rng(1);
  cv::Mat image;
  renderer.render(camera(), pose, scene, rng, image);
  // Table points 1.5 R from the contact point, on the far side from the light and on the near
  // side: the far one is in shadow.
  const auto px = [&](double dx) {
    const auto p = camera().project(pose.inverse() * Eigen::Vector3d(ball.x() + dx, 0.0, 0.0));
    EXPECT_TRUE(p);
    return image.at<cv::Vec3b>(static_cast<int>(std::lround(p->y)),
                               static_cast<int>(std::lround(p->x)));
  };
  const cv::Vec3b shadow = px(-1.5 * r), lit = px(1.5 * r);
  EXPECT_LT(shadow[1] + 40, lit[1]);
  scene.light.shadows = false;
  renderer.render(camera(), pose, scene, rng, image);
  EXPECT_NEAR(px(-1.5 * r)[1], px(1.5 * r)[1], 2);
}

TEST(ColorCamera, EachShapeCoversItsProjectedArea) {
  // A body seen straight down from 0.3 m: its top face or outline is what the camera sees.
  const double z = 0.3, f = camera().focal_px();
  struct Case {
    VisibleBody::Shape shape;
    Eigen::Vector3d half;
    double area_m2;  // the silhouette's area at the body's top (scaled by its depth below)
    double depth;    // m below the camera of the silhouette's widest section
  };
  const Case cases[] = {
      {VisibleBody::Shape::Box, {0.03, 0.02, 0.01}, 0.06 * 0.04, z - 0.01},
      {VisibleBody::Shape::Cylinder,
       {0.025, 0.025, 0.02},
       std::numbers::pi * 0.025 * 0.025,
       z - 0.02},
      {VisibleBody::Shape::Ellipsoid, {0.035, 0.02, 0.015}, std::numbers::pi * 0.035 * 0.02, z},
  };
  for (const Case& c : cases) {
    ColorScene scene;
    scene.has_table = false;
    scene.background = {0, 0, 0};
    scene.light.ambient = 1.0;
    scene.light.intensity = 0.0;  // ambient only: every visible point equally bright
    scene.sensor.supersampling = 4;
    VisibleBody b;
    b.shape = c.shape;
    b.half_extents = c.half;
    b.material.albedo = {0.8, 0.8, 0.8};
    scene.bodies.push_back(b);
    ColorRenderer renderer;
    Rng rng(1);
    cv::Mat image, grey;
    renderer.render(camera(), looking_down(Eigen::Vector3d::Zero(), z), scene, rng, image);
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    // Coverage from the anti-aliased edge: the mean of the pixels' linear brightness.
    double covered = 0;
    const double full = srgb_decode(grey.at<std::uint8_t>(48, 48) / 255.0);
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 96; ++x)
        covered += srgb_decode(grey.at<std::uint8_t>(y, x) / 255.0) / full;
    // The ellipsoid's widest section is at its centre; box and cylinder: the top face, nearer.
    const double expected = c.area_m2 * f * f / (c.depth * c.depth);
    EXPECT_NEAR(covered, expected, 0.03 * expected) << static_cast<int>(c.shape);
  }
}

TEST(ColorCamera, SameInputsGiveTheSameBytesAndNoiseComesFromTheRng) {
  const Eigen::Vector3d ball(0.45, 0.0, 0.03);
  ColorScene scene = plain_scene(ball, 0.03);
  scene.table_look.pattern = TableLook::Pattern::Grain;
  ColorRenderer a, b;
  cv::Mat x, y;
  Rng r1(3), r2(3);
  const Rng::State before = r1.state();
  a.render(camera(), looking_down(ball, 0.2), scene, r1, x);
  EXPECT_EQ(r1.state().s[0], before.s[0]);  // no sensor noise: nothing drawn
  scene.sensor.read_noise = 0.02;
  scene.sensor.shot_noise = 0.002;
  a.render(camera(), looking_down(ball, 0.2), scene, r1, x);
  b.render(camera(), looking_down(ball, 0.2), scene, r2, y);
  EXPECT_EQ(cv::norm(x, y, cv::NORM_INF), 0.0);
  b.render(camera(), looking_down(ball, 0.2), scene, r2, y);  // the stream moved on
  EXPECT_GT(cv::norm(x, y, cv::NORM_INF), 0.0);
}

TEST(ColorCamera, ExposureAndNoiseActOnTheSignal) {
  ColorScene scene;
  scene.table_look.pattern = TableLook::Pattern::Plain;
  scene.table_look.material.albedo = {0.2, 0.2, 0.2};
  ColorRenderer renderer;
  Rng rng(5);
  cv::Mat base, bright, noisy;
  const Eigen::Isometry3d pose = looking_down(Eigen::Vector3d(0.4, 0, 0), 0.3);
  renderer.render(camera(), pose, scene, rng, base);
  scene.sensor.exposure_ev = 1.0;
  renderer.render(camera(), pose, scene, rng, bright);
  // One stop doubles the linear signal.
  const double l0 = srgb_decode(cv::mean(base)[1] / 255.0),
               l1 = srgb_decode(cv::mean(bright)[1] / 255.0);
  EXPECT_NEAR(l1 / l0, 2.0, 0.05);
  scene.sensor.exposure_ev = 0.0;
  scene.sensor.read_noise = 0.01;
  renderer.render(camera(), pose, scene, rng, noisy);
  cv::Scalar mean0, std0, mean1, std1;
  cv::meanStdDev(base, mean0, std0);
  cv::meanStdDev(noisy, mean1, std1);
  EXPECT_LT(std0[1], 0.6);  // a plain lit plane: almost flat
  // 0.01 linear at ~0.21 linear is ~0.011 in sRGB per unit of linear (slope ~1.1): ~2.8 levels.
  EXPECT_NEAR(std1[1], 2.8, 0.6);
  // The noise dithers the 8-bit rounding: the mean moves to the unrounded value (within half a
  // level), not further.
  EXPECT_NEAR(mean1[1], mean0[1], 0.55);
}

TEST(ColorCamera, RejectsBadScenesNamingTheField) {
  ColorRenderer renderer;
  Rng rng;
  cv::Mat image;
  const auto rejected = [&](auto edit, const char* field) {
    ColorScene s = plain_scene(Eigen::Vector3d(0.4, 0, 0.03), 0.03);
    edit(s);
    try {
      renderer.render(camera(), looking_down(Eigen::Vector3d(0.4, 0, 0), 0.2), s, rng, image);
      ADD_FAILURE() << field << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  rejected([](ColorScene& s) { s.bodies[0].half_extents.x() = 0; }, "bodies[0].half_extents");
  rejected([](ColorScene& s) { s.bodies[0].material.albedo[1] = 1.5; }, "albedo");
  rejected([](ColorScene& s) { s.sensor.supersampling = 0; }, "supersampling");
  rejected([](ColorScene& s) { s.sensor.read_noise = NAN; }, "read_noise");
  rejected([](ColorScene& s) { s.light.base_to_light.setZero(); }, "base_to_light");
  rejected([](ColorScene& s) { s.table_look.pattern_contrast = 1.0; }, "pattern_contrast");
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = NAN;
  EXPECT_THROW(renderer.render(camera(), bad, plain_scene({0.4, 0, 0.03}, 0.03), rng, image),
               ConfigError);
}

TEST(ColorCamera, SrgbEncodingRoundTrips) {
  for (double v : {0.0, 0.001, 0.0031308, 0.01, 0.2, 0.5, 1.0}) {
    EXPECT_NEAR(srgb_decode(srgb_encode(v)), v, 1e-12);
  }
  EXPECT_NEAR(srgb_encode(0.18), 0.4614, 1e-3);  // mid grey
  EXPECT_NEAR(srgb_encode(2.0), 1.0, 1e-12);     // clipped
}

// ---- appearance ----

TEST(Appearance, DistractorsRestOnTheTableApartFromTheTargetInOtherColours) {
  AppearanceConfig c;
  c.distractors_min = 2;
  c.distractors_max = 4;
  const TableConfig table;
  const double r = 0.03;
  const Eigen::Vector3d ball(0.45, 0.0, r);
  int total = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    Rng rng(seed);
    const ColorScene s = draw_appearance(c, table, ball, r, rng);
    ASSERT_GE(s.bodies.size(), 1u);
    const int n = static_cast<int>(s.bodies.size()) - 1;
    EXPECT_GE(n, 2);
    EXPECT_LE(n, 4);
    total += n;
    for (int i = 1; i <= n; ++i) {
      const VisibleBody& d = s.bodies[i];
      const Eigen::Vector3d p = d.base_T_body.translation();
      EXPECT_NEAR(p.z(), d.half_extents.z(), 1e-12);  // resting on the table, upright
      EXPECT_GE((p - ball).norm(), r + d.bounding_radius());
      // Another hue than the target's (or no hue at all).
      cv::Mat px(1, 1, CV_8UC3), hsv;
      for (int k = 0; k < 3; ++k)
        px.at<cv::Vec3b>(0, 0)[2 - k] =
            static_cast<std::uint8_t>(255 * srgb_encode(d.material.albedo[k]));
      cv::cvtColor(px, hsv, cv::COLOR_BGR2HSV);
      const cv::Vec3b h = hsv.at<cv::Vec3b>(0, 0);
      const double gap = std::min(std::abs(h[0] * 2.0 - 8.0), 360.0 - std::abs(h[0] * 2.0 - 8.0));
      EXPECT_TRUE(h[1] < 60 || gap >= 60.0 - 6.0 - 3.0)
          << "hue " << h[0] * 2 << " sat " << int(h[1]);
    }
  }
  EXPECT_GT(total, 80);  // about 3 on average
  Rng rng(1);
  EXPECT_EQ(draw_appearance({}, table, ball, r, rng).bodies.size(), 1u);
}

// The range evaluation uses for `--detector hsv`: on rendered frames under varied light and
// tables with distractors, the HSV detector finds the ball where the exact mask says it is.
TEST(Appearance, TheTargetsHsvRangeFindsTheRenderedBallAmongDistractors) {
  AppearanceConfig c;
  c.distractors_min = 2;
  c.distractors_max = 4;
  c.vary_lighting = true;
  c.vary_sensor = true;
  const vision::HsvRange range = target_hsv_range(c);
  int found = 0, close = 0;
  const int n = 40;
  ColorRenderer renderer;
  for (int i = 0; i < n; ++i) {
    Rng rng(100 + i);
    const double r = 0.025 + 0.0005 * i;
    const Eigen::Vector3d ball(0.4 + 0.003 * i, -0.05 + 0.0025 * i, r);
    const ColorScene s = draw_appearance(c, TableConfig{}, ball, r, rng);
    const Eigen::Isometry3d pose = looking_down(
        ball + Eigen::Vector3d(0.02 * std::cos(i), 0.02 * std::sin(i), 0), 0.15 + 0.004 * i);
    cv::Mat image, exact;
    renderer.render(camera(), pose, s, rng, image);
    render_sphere_mask(camera(), pose.inverse() * ball, r, exact);
    vision::HsvDetector detector({.segmentation = {.range = range, .convex_hull = true}});
    const auto seen = detector.detect({.image = image}).circle();
    const auto truth = vision::circle_from_mask(exact);
    ASSERT_TRUE(truth);
    if (!seen) continue;
    ++found;
    // Shading, highlights and blur move a real segmentation's circle by a pixel or so.
    if (cv::norm(seen->centre - truth->centre) < 1.5 &&
        std::abs(seen->radius - truth->radius) < 1.5) {
      ++close;
    }
  }
  EXPECT_EQ(found, n);
  EXPECT_GE(close, n - 2);
}

TEST(Appearance, RejectsBadConfigsNamingTheField) {
  Rng rng;
  const auto rejected = [&](auto edit, const char* field) {
    AppearanceConfig c;
    edit(c);
    try {
      draw_appearance(c, TableConfig{}, {0.4, 0, 0.03}, 0.03, rng);
      ADD_FAILURE() << field << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  rejected([](auto& c) { c.target_hue_deg = 360; }, "target_hue_deg");
  rejected([](auto& c) { c.distractors_max = 9; }, "distractors_max");
  rejected([](auto& c) { c.distractors_min = 3, c.distractors_max = 2; }, "distractors_max");
  rejected([](auto& c) { c.distractor_distance_max = 0.01; }, "distractor_distance_max");
  EXPECT_THROW(draw_appearance({}, TableConfig{}, {0.4, 0, 0.03}, 0.0, rng), ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
