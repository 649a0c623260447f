// The baselines' laws on their own: the IBVS interaction matrix against finite differences of
// the features of an exactly projected ball, the IBVS control law and its closing rule, and the
// sequential baseline's gripper schedule.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>

#include "seegrasp/core/error.hpp"
#include "seegrasp/eval/ibvs_policy.hpp"
#include "seegrasp/eval/sequential_policy.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::eval {
namespace {

constexpr int kSize = 96;
constexpr double kFov = 70.0;
constexpr double kRadius = 0.03;

// The features IBVS reads, from the exact silhouette of a ball centred at `c` (camera frame):
// the ellipse's centre and equal-area radius, in normalised coordinates.
Eigen::Vector3d exact_features(const Eigen::Vector3d& c) {
  const sim::PinholeCamera camera({.fov_deg = kFov, .resolution = kSize});
  const sim::SphereProjection p = sim::project_sphere(camera, c, kRadius);
  const double f = camera.focal_px();
  const cv::Point2d pp = camera.principal_point();
  return Eigen::Vector3d((p.centre.x - pp.x) / f, (p.centre.y - pp.y) / f,
                         p.equal_area_radius / f);
}

// ds/dv by central differences: a camera moving by v dt sees the ball move by -v dt.
Eigen::Matrix3d finite_difference_interaction(const Eigen::Vector3d& c) {
  Eigen::Matrix3d l;
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(k);
    l.col(k) = (exact_features(c - d) - exact_features(c + d)) / (2 * h);
  }
  return l;
}

TEST(IbvsInteractionMatrix, MatchesFiniteDifferencesOfTheProjectedFeatures) {
  // Far from the ball the point model and rho ~ R / Z are exact to first order; near it (R / Z =
  // 0.3, the stopping distance) rho's true slope is steeper by 1 / cos^2(asin(R / Z)) (~ 10%) and
  // the centroid of an off-axis silhouette lies beyond the centre's projection.
  struct Case {
    Eigen::Vector3d c;
    double tolerance;  // relative to the largest entry
  };
  for (const Case& k : {Case{{0.01, -0.02, 0.60}, 0.01}, Case{{-0.03, 0.02, 0.35}, 0.03},
                        Case{{0.004, -0.002, 0.10}, 0.12}}) {
    const Eigen::Vector3d s = exact_features(k.c);
    const Eigen::Matrix3d analytic = ibvs_interaction_matrix(s, ibvs_depth(kRadius, s.z()));
    const Eigen::Matrix3d numeric = finite_difference_interaction(k.c);
    const double scale = numeric.cwiseAbs().maxCoeff();
    EXPECT_LE((analytic - numeric).cwiseAbs().maxCoeff(), k.tolerance * scale)
        << "ball at " << k.c.transpose() << "\nanalytic\n" << analytic << "\nnumeric\n" << numeric;
  }
  // The depth the law uses is the true one on the axis.
  const Eigen::Vector3d s = exact_features({0, 0, 0.2});
  EXPECT_NEAR(ibvs_depth(kRadius, s.z()), 0.2, 1e-9);
}

cv::Mat disc_image(const Eigen::Vector3d& c) {
  const sim::PinholeCamera camera({.fov_deg = kFov, .resolution = kSize});
  cv::Mat mask, iconic;
  sim::render_sphere_mask(camera, c, kRadius, mask);
  vision::render_iconic_from_mask(mask, {.size = kSize, .channels = 1}, iconic);
  return iconic;
}

TEST(IbvsPolicy, TheLawIsMinusLambdaLInverseTimesTheErrorAndClosesInsideTheTolerance) {
  IbvsConfig config;
  config.close_tolerance = 0.02;
  IbvsPolicy policy({.size = kSize, .channels = 1}, kFov, kRadius, config, {}, 0.4);
  policy.set_target(cv::Mat::zeros(kSize, kSize, CV_8UC1));
  const nn::LabelNormalization n = policy.label_normalization();
  // Off the goal: v = -lambda L^-1 e on the features it measured (below the 1 m/s cap), the hand
  // held pre-shaped.
  const double d = sim::grasp_distance(kRadius, kFov);
  std::array<double, 4> out = n.to_physical(policy.predict(disc_image({0.01, -0.005, d + 0.05})));
  const Eigen::Vector3d e = policy.last_error();
  const vision::TargetImageConfig target;
  const double f = 0.5 * kSize / std::tan(0.5 * kFov * std::numbers::pi / 180.0);
  const Eigen::Vector3d s(e.x(), e.y(), e.z() + target.radius_fraction * kSize / f);
  const Eigen::Matrix3d l = ibvs_interaction_matrix(s, ibvs_depth(kRadius, s.z()));
  const Eigen::Vector3d expected = -config.gain(e.norm()) * l.inverse() * e;
  ASSERT_LT(expected.norm(), config.max_speed);
  EXPECT_LT((policy.last_velocity() - expected).norm(), 1e-9 * expected.norm());
  EXPECT_NEAR(out[3], 0.4, 1e-6) << "pre-shaped until the error is small";
  // At the goal (the ball at its stopping distance on the axis) the error is inside the tolerance:
  // the hand closes, and stays closing even if the error grows again.
  out = n.to_physical(policy.predict(disc_image({0.0, 0.0, d})));
  EXPECT_LT(policy.last_error().norm(), config.close_tolerance);
  EXPECT_NEAR(out[3], 0.0, 1e-6);
  out = n.to_physical(policy.predict(disc_image({0.03, -0.02, 0.3})));
  EXPECT_NEAR(out[3], 0.0, 1e-6);
  // Without a tolerance it never closes on its own (the Controller closes at convergence).
  config.close_tolerance = 0.0;
  IbvsPolicy textbook({.size = kSize, .channels = 1}, kFov, kRadius, config);
  out = textbook.label_normalization().to_physical(textbook.predict(disc_image({0.0, 0.0, d})));
  EXPECT_NEAR(out[3], 1.0, 1e-6);
}

// A policy that always outputs the same raw values, to see what the wrapper changes.
class Constant final : public control::Policy {
 public:
  vision::IconicConfig input() const override { return {.size = kSize, .channels = 1}; }
  nn::LabelNormalization label_normalization() const override {
    return nn::LabelNormalization{{-0.5, -0.5, -0.5, 0.0}, {0.5, 0.5, 0.5, 1.0}};
  }
  void set_target(const cv::Mat&) override {}
  std::array<float, 4> predict(const cv::Mat&) override { return {0.6f, 0.5f, 0.9f, 0.1f}; }
  std::string describe() const override { return "constant"; }
};

TEST(SequentialPolicy, HoldsItsOpeningWhateverTheInnerWidthAndKeepsTheVelocity) {
  const cv::Mat image = cv::Mat::zeros(kSize, kSize, CV_8UC1);
  for (double opening : {1.0, 0.25, 0.0}) {
    SequentialPolicy policy(std::make_unique<Constant>(), opening);
    const std::array<float, 4> raw = policy.predict(image);
    const std::array<double, 4> physical = policy.label_normalization().to_physical(raw);
    EXPECT_NEAR(physical[3], opening, 1e-6);
    EXPECT_FLOAT_EQ(raw[0], 0.6f);
    EXPECT_FLOAT_EQ(raw[1], 0.5f);
    EXPECT_FLOAT_EQ(raw[2], 0.9f);
    EXPECT_EQ(policy.last_output(), raw);
  }
  EXPECT_THROW(SequentialPolicy(std::make_unique<Constant>(), 1.5), ConfigError);
  EXPECT_THROW(SequentialPolicy(nullptr), ConfigError);
}

TEST(SequentialPolicy, AnImageTriggerClosesOnASteadyImageOnlyAfterItsFrames) {
  const double d = sim::grasp_distance(kRadius, kFov);
  const DiscFeatures features(kSize, kFov, {});
  const ImageCloseTrigger trigger{.close_error = 0.02, .steady_ticks = 3};
  SequentialPolicy policy(std::make_unique<Constant>(), 0.5, trigger, features);
  const auto width = [&](const cv::Mat& image) {
    return policy.label_normalization().to_physical(policy.predict(image))[3];
  };
  const cv::Mat at_goal = disc_image({0.0, 0.0, d});
  const cv::Mat off = disc_image({0.02, 0.0, d + 0.04});
  ASSERT_LT(features.error(*features.features(at_goal)).norm(), trigger.close_error);
  ASSERT_GT(features.error(*features.features(off)).norm(), trigger.close_error);
  // Two steady frames, then one off: the count starts again.
  EXPECT_NEAR(width(at_goal), 0.5, 1e-6);
  EXPECT_NEAR(width(at_goal), 0.5, 1e-6);
  EXPECT_NEAR(width(off), 0.5, 1e-6);
  EXPECT_NEAR(width(at_goal), 0.5, 1e-6);
  EXPECT_NEAR(width(at_goal), 0.5, 1e-6);
  // The third frame in a row closes the hand, and it stays closing.
  EXPECT_NEAR(width(at_goal), 0.0, 1e-6);
  EXPECT_NEAR(width(off), 0.0, 1e-6);
  EXPECT_NEAR(width(cv::Mat::zeros(kSize, kSize, CV_8UC1)), 0.0, 1e-6);
  EXPECT_THROW(SequentialPolicy(std::make_unique<Constant>(), 0.5,
                                ImageCloseTrigger{.close_error = 0.0}, features),
               ConfigError);
}

TEST(DiscFeatures, AreTheNormalisedCentroidAndRadiusAgainstTheTarget) {
  const DiscFeatures features(kSize, kFov, {});
  const Eigen::Vector3d c(0.01, -0.005, 0.25);
  const std::optional<Eigen::Vector3d> s = features.features(disc_image(c));
  ASSERT_TRUE(s);
  // The rendered disc's features against the exact projection, to a tenth of a pixel.
  const double f = 0.5 * kSize / std::tan(0.5 * kFov * std::numbers::pi / 180.0);
  EXPECT_LT((*s - exact_features(c)).norm() * f, 0.1);
  EXPECT_NEAR(features.error(*s).z(), s->z() - features.desired_rho(), 1e-15);
  EXPECT_FALSE(features.features(cv::Mat::zeros(kSize, kSize, CV_8UC1)));
}

}  // namespace
}  // namespace seegrasp::eval
