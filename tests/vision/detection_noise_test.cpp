#include "seegrasp/vision/detection_noise.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>

#include "seegrasp/core/error.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::vision {
namespace {

const cv::Size kImage(96, 96);
const Circle kBall{{40.3, 52.7}, 12.5};

TEST(DetectionNoise, AllOffPassesTheDetectionThroughAndDrawsNothing) {
  DetectionNoise noise;
  Rng rng(1);
  const Rng::State before = rng.state();
  AppliedNoise applied;
  const std::optional<Circle> out = noise.apply(kBall, kImage, rng, &applied);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->centre, kBall.centre);
  EXPECT_EQ(out->radius, kBall.radius);
  EXPECT_FALSE(applied.jitter || applied.occlusion || applied.box || applied.dropout ||
               applied.false_detection || applied.delayed);
  EXPECT_FALSE(noise.apply(std::nullopt, kImage, rng));
  const Rng::State after = rng.state();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(before.s[i], after.s[i]);
}

TEST(DetectionNoise, JitterHasTheConfiguredSpreadAndBias) {
  DetectionNoiseConfig c;
  c.centre_jitter_px = 2.0;
  c.size_bias = -0.05;
  c.size_jitter = 0.05;
  DetectionNoise noise(c);
  Rng rng(7);
  double sx = 0, sxx = 0, ss = 0, sss = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const std::optional<Circle> out = noise.apply(kBall, kImage, rng);
    ASSERT_TRUE(out);
    const double dx = out->centre.x - kBall.centre.x;
    const double s = out->radius / kBall.radius - 1.0;
    sx += dx, sxx += dx * dx, ss += s, sss += s * s;
  }
  const double mean_s = ss / n;
  // A normal cut at 3 sigma keeps 99.7 % of its mass: the spread is within a few % of sigma.
  EXPECT_NEAR(sx / n, 0.0, 0.1);
  EXPECT_NEAR(std::sqrt(sxx / n), 2.0, 0.1);
  EXPECT_NEAR(mean_s, -0.05, 0.003);
  EXPECT_NEAR(std::sqrt(sss / n - mean_s * mean_s), 0.05, 0.003);
}

// The analytic occluded disc against the same cut made in a finely sampled mask.
TEST(DetectionNoise, OcclusionMatchesTheCentroidAndAreaOfACutMask) {
  const Circle big{{200.0, 210.0}, 150.0};
  for (double fraction : {0.1, 0.3, 0.6, 0.9}) {
    for (bool top : {true, false}) {
      cv::Rect2d box;
      const std::optional<Circle> cut = occlude_circle(big, fraction, top, &box);
      ASSERT_TRUE(cut);
      cv::Mat mask(420, 400, CV_8UC1, cv::Scalar(0));
      cv::Mat disc;
      render_iconic_from_circle(big, mask.size(), {.size = 400, .channels = 1}, disc);
      disc.copyTo(mask(cv::Rect(0, 10, 400, 400)));  // the crop drops 10 rows top and bottom
      const double y_cut = top ? big.centre.y - big.radius + 2 * big.radius * fraction
                               : big.centre.y + big.radius - 2 * big.radius * fraction;
      for (int row = 0; row < mask.rows; ++row) {
        if ((top && row < y_cut) || (!top && row > y_cut)) std::memset(mask.ptr(row), 0, mask.cols);
      }
      const std::optional<Circle> measured = circle_from_mask(mask);
      ASSERT_TRUE(measured);
      EXPECT_NEAR(cut->centre.x, measured->centre.x, 0.05);
      EXPECT_NEAR(cut->centre.y, measured->centre.y, 0.6) << fraction << " " << top;
      EXPECT_NEAR(cut->radius, measured->radius, 0.6) << fraction << " " << top;
      EXPECT_LT(cut->radius, big.radius);
      // The centroid moves away from the cut; the visible box ends at the cut.
      EXPECT_EQ(cut->centre.y > big.centre.y, top);
      EXPECT_NEAR(top ? box.y : box.y + box.height, y_cut, 1e-9);
      // Past the middle the widest visible row is the cut itself.
      const double d = big.radius * (1 - 2 * fraction);
      const double half = fraction <= 0.5 ? big.radius : std::sqrt(big.radius * big.radius - d * d);
      EXPECT_NEAR(box.width, 2 * half, 1e-9);
    }
  }
  EXPECT_FALSE(occlude_circle(big, 1.0, true));
}

TEST(DetectionNoise, FingerOcclusionCutsFromTheTopOrBottomOnly) {
  DetectionNoiseConfig c;
  c.occlusion_probability = 1.0;
  c.occlusion_max_fraction = 0.4;
  DetectionNoise noise(c);
  Rng rng(3);
  int up = 0, down = 0;
  for (int i = 0; i < 200; ++i) {
    AppliedNoise applied;
    const std::optional<Circle> out = noise.apply(kBall, kImage, rng, &applied);
    ASSERT_TRUE(applied.occlusion);
    ASSERT_TRUE(out);
    EXPECT_LE(out->radius, kBall.radius);
    EXPECT_EQ(out->centre.x, kBall.centre.x);
    if (out->centre.y > kBall.centre.y + 0.05) ++down;
    if (out->centre.y < kBall.centre.y - 0.05) ++up;
  }
  EXPECT_GT(up, 60);
  EXPECT_GT(down, 60);
}

TEST(DetectionNoise, ABoxWithoutEdgeJitterGivesTheSameCircle) {
  DetectionNoiseConfig c;
  c.box_probability = 1.0;
  DetectionNoise noise(c);
  Rng rng(5);
  AppliedNoise applied;
  const std::optional<Circle> out = noise.apply(kBall, kImage, rng, &applied);
  ASSERT_TRUE(applied.box);
  ASSERT_TRUE(out);
  EXPECT_NEAR(out->centre.x, kBall.centre.x, 1e-12);
  EXPECT_NEAR(out->centre.y, kBall.centre.y, 1e-12);
  EXPECT_NEAR(out->radius, kBall.radius, 1e-12);
}

TEST(DetectionNoise, DropoutsAndFalseDetectionsComeAtTheirRates) {
  DetectionNoiseConfig c;
  c.dropout_rate = 0.1;
  c.false_detection_rate = 0.05;
  DetectionNoise noise(c);
  Rng rng(11);
  int dropped = 0, spurious = 0, missing = 0;
  const int n = 10000;
  for (int i = 0; i < n; ++i) {
    AppliedNoise a;
    const std::optional<Circle> out = noise.apply(kBall, kImage, rng, &a);
    dropped += a.dropout;
    spurious += a.false_detection;
    missing += !out.has_value();
    if (a.false_detection) {
      ASSERT_TRUE(out);
      EXPECT_GE(out->centre.x, -0.5);
      EXPECT_LT(out->centre.x, 95.5);
      EXPECT_GE(out->radius, 0.03 * 96);
      EXPECT_LE(out->radius, 0.25 * 96);
    }
  }
  // Binomial: 4 standard deviations.
  EXPECT_NEAR(dropped, 0.1 * n, 4 * std::sqrt(n * 0.1 * 0.9));
  EXPECT_NEAR(spurious, 0.05 * n, 4 * std::sqrt(n * 0.05 * 0.95));
  // A false detection also fills a dropped frame.
  EXPECT_NEAR(missing, 0.1 * 0.95 * n, 4 * std::sqrt(n * 0.095 * 0.905));
}

TEST(DetectionNoise, LatencyDeliversEachFrameThatManyFramesLater) {
  DetectionNoiseConfig c;
  c.latency_frames = 3;
  DetectionNoise noise(c);
  Rng rng(1);
  for (int round = 0; round < 2; ++round) {
    for (int k = 0; k < 10; ++k) {
      const Circle in{{static_cast<double>(k), 1.0}, 5.0};
      const std::optional<Circle> out = noise.apply(in, kImage, rng);
      if (k < 3) {
        EXPECT_FALSE(out) << k;  // still on its way
      } else {
        ASSERT_TRUE(out);
        EXPECT_EQ(out->centre.x, k - 3);
      }
    }
    noise.reset();  // a new episode starts empty
  }
}

TEST(DetectionNoise, TheSameRngStateGivesTheSameDetections) {
  const DetectionNoiseConfig c = DetectionNoiseConfig::training_default();
  DetectionNoise x(c), y(c);
  Rng a(42), b(42);
  for (int i = 0; i < 200; ++i) {
    const auto p = x.apply(kBall, kImage, a), q = y.apply(kBall, kImage, b);
    ASSERT_EQ(p.has_value(), q.has_value());
    if (p) {
      EXPECT_EQ(p->centre, q->centre);
      EXPECT_EQ(p->radius, q->radius);
    }
  }
}

TEST(DetectionNoise, RejectsBadConfigs) {
  const auto rejected = [](auto edit, const char* field) {
    DetectionNoiseConfig c;
    edit(c);
    try {
      c.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  rejected([](auto& c) { c.jitter_probability = 1.5; }, "jitter_probability");
  rejected([](auto& c) { c.centre_jitter_px = NAN; }, "centre_jitter_px");
  rejected([](auto& c) { c.size_bias = -0.7; }, "size_bias");
  rejected([](auto& c) { c.occlusion_max_fraction = 1.0; }, "occlusion_max_fraction");
  rejected([](auto& c) { c.dropout_rate = -0.1; }, "dropout_rate");
  rejected([](auto& c) { c.false_radius_max = 0.01; }, "false_radius_max");
  rejected([](auto& c) { c.latency_frames = -1; }, "latency_frames");
  EXPECT_THROW(DetectionNoise(DetectionNoiseConfig{.dropout_rate = 2.0}), ConfigError);
  EXPECT_NO_THROW(DetectionNoiseConfig::training_default().validate());
  EXPECT_FALSE(DetectionNoiseConfig::none().any());
  EXPECT_TRUE(DetectionNoiseConfig::training_default().any());
}

TEST(DetectionNoise, ParsesTextAndNamesWhatIsWrong) {
  const DetectionNoiseConfig c =
      parse_detection_noise("centre_jitter_px=2, size_jitter=0.05,dropout_rate=0.1", "--noise");
  EXPECT_EQ(c.centre_jitter_px, 2.0);
  EXPECT_EQ(c.size_jitter, 0.05);
  EXPECT_EQ(c.dropout_rate, 0.1);
  EXPECT_EQ(c.box_probability, 0.0);
  const DetectionNoiseConfig t = parse_detection_noise("training,latency_frames=2", "--noise");
  EXPECT_EQ(t.box_probability, DetectionNoiseConfig::training_default().box_probability);
  EXPECT_EQ(t.latency_frames, 2);
  const DetectionNoiseConfig r = parse_detection_noise("robust", "--noise");
  EXPECT_EQ(r.centre_jitter_px, 2.0);
  EXPECT_EQ(r.size_jitter, 0.05);
  EXPECT_EQ(r.jitter_probability, 1.0);
  EXPECT_EQ(r.dropout_rate, 0.0) << "the controller, not the training images, handles dropouts";
  EXPECT_EQ(r.box_probability, DetectionNoiseConfig::training_default().box_probability);
  EXPECT_FALSE(parse_detection_noise("", "--noise").any());
  EXPECT_FALSE(parse_detection_noise("training,none", "--noise").any());
  for (const char* bad : {"centre=2", "dropout_rate", "dropout_rate=x", "latency_frames=1.5",
                          "dropout_rate=3", "a,,b"}) {
    try {
      parse_detection_noise(bad, "--noise");
      ADD_FAILURE() << bad << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("--noise"), std::string::npos) << e.what();
    }
  }
  // Every field has a name that parses back.
  for (const auto& [name, value] : noise_fields(DetectionNoiseConfig::training_default())) {
    std::ostringstream item;
    item << name << "=" << value;
    EXPECT_NO_THROW(parse_detection_noise(item.str(), "x")) << item.str();
  }
}

TEST(DetectionNoise, ScalingMultipliesMagnitudesAndRatesAndCapsRates) {
  const DetectionNoiseConfig c =
      parse_detection_noise("centre_jitter_px=2,size_jitter=0.05,dropout_rate=0.4,"
                            "false_detection_rate=0.1,latency_frames=2", "t");
  // A delay is not a magnitude: scale 0 leaves the latency alone.
  EXPECT_TRUE(scaled(c, 0.0).any());
  DetectionNoiseConfig no_delay = c;
  no_delay.latency_frames = 0;
  EXPECT_FALSE(scaled(no_delay, 0.0).any());
  const DetectionNoiseConfig d = scaled(c, 2.0);
  EXPECT_EQ(d.centre_jitter_px, 4.0);
  EXPECT_EQ(d.size_jitter, 0.1);
  EXPECT_EQ(d.dropout_rate, 0.8);
  EXPECT_EQ(d.false_detection_rate, 0.2);
  EXPECT_EQ(d.latency_frames, 2);
  EXPECT_NO_THROW(d.validate());
  const DetectionNoiseConfig big = scaled(c, 10.0);
  EXPECT_EQ(big.dropout_rate, 1.0);
  EXPECT_NO_THROW(big.validate());
  EXPECT_THROW(scaled(c, -1.0), ConfigError);
}

}  // namespace
}  // namespace seegrasp::vision
