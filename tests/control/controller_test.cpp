#include "seegrasp/control/controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <string>

#include "fake_policy.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::control {
namespace {

using testing::FakePolicy;
using testing::raw_for;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kSize = 32;
const cv::Size kImage(640, 480);

// A controller whose policy returns *output (changeable by the test), and a detection that is
// always drawn (a disc in the middle of a 640x480 image).
struct Rig {
  std::array<float, 4> output = raw_for(0.1, 0.0, 0.0, 1.0);
  bool throw_next = false;
  FakePolicy* policy = nullptr;
  Controller controller;

  explicit Rig(const ControllerConfig& config = {}, int channels = 1)
      : controller(make(config, channels)) {}

  Controller make(const ControllerConfig& config, int channels) {
    auto p = std::make_unique<FakePolicy>(kSize, channels, [this](const cv::Mat&) {
      if (throw_next) throw std::runtime_error("boom");
      return output;
    });
    policy = p.get();
    return Controller(std::move(p), config);
  }
  Command tick(double dt = 0.04) { return controller.tick(detection(), dt); }
  static Observation detection() { return Observation::from_circle({320, 240}, 60, kImage); }
};

std::string message_of(const ControllerConfig& config) {
  try {
    config.validate();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ControllerConfig, DefaultsValidateAndStayWellInsideThePandaLimits) {
  const ControllerConfig c;
  EXPECT_NO_THROW(c.validate());
  EXPECT_LE(c.max_speed, 0.25 * 1.7);
  EXPECT_LE(c.max_accel, 0.25 * 13.0);
  EXPECT_LE(c.max_jerk, 0.01 * 6500.0);
  // The Panda's Cartesian rotation limits: 2.5 rad/s, 25 rad/s^2, 12500 rad/s^3.
  EXPECT_LE(c.max_yaw_rate, 0.35 * 2.5);
  EXPECT_LE(c.max_yaw_accel, 0.2 * 25.0);
  EXPECT_LE(c.max_yaw_jerk, 0.01 * 12500.0);
  EXPECT_EQ(c.stop_speed, 0.025);
  EXPECT_FALSE(c.max_width.has_value());  // taken from the model
  EXPECT_EQ(c.max_width_speed, 0.1);
}

TEST(ControllerConfig, ValidateRejectsNanNegativeAndZeroLimitsNamingTheField) {
  struct Field {
    const char* name;
    double ControllerConfig::*member;
  };
  const Field limits[] = {{"max_speed", &ControllerConfig::max_speed},
                          {"max_accel", &ControllerConfig::max_accel},
                          {"max_jerk", &ControllerConfig::max_jerk},
                          {"max_yaw_rate", &ControllerConfig::max_yaw_rate},
                          {"max_yaw_accel", &ControllerConfig::max_yaw_accel},
                          {"max_yaw_jerk", &ControllerConfig::max_yaw_jerk},
                          {"max_width_speed", &ControllerConfig::max_width_speed},
                          {"period_s", &ControllerConfig::period_s}};
  for (const Field& f : limits) {
    for (double bad : {kNan, -1.0, 0.0, kInf, -kInf}) {
      ControllerConfig c;
      c.*f.member = bad;
      const std::string m = message_of(c);
      EXPECT_NE(m.find(std::string("ControllerConfig.") + f.name), std::string::npos)
          << f.name << " = " << bad << " gave \"" << m << "\"";
    }
  }
  // The fields where zero means "disabled" still reject NaN and negative values.
  for (double bad : {kNan, -0.01, kInf}) {
    ControllerConfig c;
    c.stop_speed = bad;
    EXPECT_NE(message_of(c).find("ControllerConfig.stop_speed"), std::string::npos) << bad;
    c = ControllerConfig{};
    c.stale_after_s = bad;
    EXPECT_NE(message_of(c).find("ControllerConfig.stale_after_s"), std::string::npos) << bad;
    c = ControllerConfig{};
    c.object_width = bad;
    EXPECT_NE(message_of(c).find("ControllerConfig.object_width"), std::string::npos) << bad;
    c = ControllerConfig{};
    c.max_width = bad;  // unset is "the model's"; a value must be an opening
    EXPECT_NE(message_of(c).find("ControllerConfig.max_width"), std::string::npos) << bad;
  }
  EXPECT_NE(message_of({.max_width = 0.0}).find("ControllerConfig.max_width"), std::string::npos);
  EXPECT_NO_THROW((ControllerConfig{.max_width = std::nullopt}.validate()));
  EXPECT_NO_THROW((ControllerConfig{.stop_speed = 0.0}.validate()));
  EXPECT_NO_THROW((ControllerConfig{.stale_after_s = 0.0}.validate()));
  EXPECT_NO_THROW((ControllerConfig{.object_width = 0.0}.validate()));
}

TEST(ControllerConfig, ValidateRejectsInconsistentFields) {
  EXPECT_NE(message_of({.max_speed = 0.2, .stop_speed = 0.2}).find("stop_speed"),
            std::string::npos);
  EXPECT_NE(message_of({.object_width = 0.09, .max_width = 0.08}).find("object_width"),
            std::string::npos);
  EXPECT_NE(message_of({.stale_after_s = 0.03}).find("stale_after"), std::string::npos);
  EXPECT_NE(message_of({.inference_threads = -1}).find("inference_threads"), std::string::npos);
  EXPECT_NE(message_of({.inference_threads = 257}).find("inference_threads"), std::string::npos);
  EXPECT_NO_THROW((ControllerConfig{.inference_threads = 0}.validate()));  // all cores
  EXPECT_THROW(ControllerConfig{.max_jerk = kNan}.validate(), ConfigError);
  EXPECT_NE(message_of({.max_yaw_rate = 0.5, .stop_yaw_rate = 0.5}).find("stop_yaw_rate"),
            std::string::npos);
  EXPECT_NE(message_of({.stop_yaw_rate = -0.1}).find("stop_yaw_rate"), std::string::npos);
}

// A detection's direction reaches a policy that draws ellipses, and stays out of one that draws
// the paper's disc.
TEST(Controller, DrawsTheDetectionsEllipseForAPolicyThatTakesOne) {
  for (const auto shape : {vision::IconicShape::Ellipse, vision::IconicShape::Disc}) {
    std::optional<vision::Circle> seen;
    auto policy = std::make_unique<FakePolicy>(64, 1, [&](const cv::Mat& current) {
      seen = vision::circle_from_mask(current);
      return raw_for(0.0, 0.0, 0.0, 0.5);
    });
    policy->shape = shape;
    Controller controller(std::move(policy), ControllerConfig{});
    const vision::Circle detection{{300.0, 250.0}, 60.0, 2.0, 0.5};
    controller.tick(Observation::from_circle(detection, {640, 480}), 0.04);
    ASSERT_TRUE(seen.has_value());
    if (shape == vision::IconicShape::Ellipse) {
      EXPECT_NEAR(seen->elongation, 2.0, 0.05);
      EXPECT_NEAR(seen->angle, 0.5, 0.02);
    } else {
      EXPECT_NEAR(seen->elongation, 1.0, 0.01);
    }
  }
  const vision::Circle bad{{300.0, 250.0}, 60.0, 0.5, 0.0};
  EXPECT_EQ(Observation::from_circle(bad, {640, 480}).kind(), Observation::Kind::Invalid);
}

TEST(Controller, RefusesAnInvalidConfigOrANullPolicy) {
  EXPECT_THROW(Controller(nullptr), ConfigError);
  auto p =
      std::make_unique<FakePolicy>(kSize, 1, [](const cv::Mat&) { return std::array<float, 4>{}; });
  EXPECT_THROW(Controller(std::move(p), ControllerConfig{.max_accel = -1}), ConfigError);
}

// The gripper opening comes from what the policy was trained for, unless it records nothing.
TEST(Controller, TakesMaxWidthFromThePolicysSetupAndRefusesAContradiction) {
  const auto zero = [](const cv::Mat&) { return std::array<float, 4>{}; };
  Controller taken(std::make_unique<FakePolicy>(kSize, 1, zero), ControllerConfig{});
  EXPECT_EQ(taken.config().max_width, 0.08);
  EXPECT_TRUE(taken.setup_recorded());

  try {
    Controller(std::make_unique<FakePolicy>(kSize, 1, zero), ControllerConfig{.max_width = 0.1});
    ADD_FAILURE() << "accepted max_width 0.1 against a policy trained for 0.08";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("max_width = 0.1 m contradicts fake policy"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("gripper_max_width = 0.08 m"), std::string::npos)
        << e.what();
  }

  auto unknown = std::make_unique<FakePolicy>(kSize, 1, zero);
  unknown->trained_for.reset();
  EXPECT_THROW(Controller(std::move(unknown), ControllerConfig{}), ConfigError);
  unknown = std::make_unique<FakePolicy>(kSize, 1, zero);
  unknown->trained_for.reset();
  Controller given(std::move(unknown), ControllerConfig{.max_width = 0.12});
  EXPECT_EQ(given.config().max_width, 0.12);
  EXPECT_FALSE(given.setup_recorded());
  // Opens from 0.12 m and closes toward w_s at max_width_speed.
  EXPECT_NEAR(given.tick(Rig::detection(), 0.04).gripper_width, 0.12 - 0.1 * 0.04, 1e-12);
}

TEST(Controller, SetsTheFixedTargetAtConstruction) {
  Rig rig;
  EXPECT_EQ(rig.policy->targets_set, 1);
  EXPECT_EQ(rig.controller.iconic_config().size, kSize);
}

TEST(Controller, FollowsTheNetworkAndMapsTheWidth) {
  Rig rig(ControllerConfig{.object_width = 0.04});
  rig.output = raw_for(0.1, -0.05, 0.02, 0.5);
  Command c;
  for (int i = 0; i < 50; ++i) c = rig.tick();
  EXPECT_EQ(c.status, Status::Approaching);
  // Exactly what the network said (to float precision: raw outputs are float).
  EXPECT_LT((c.camera_linear_velocity - Eigen::Vector3d(0.1, -0.05, 0.02)).norm(), 1e-7);
  // w_s + n (w_max - w_s) = 0.04 + 0.5 * 0.04
  EXPECT_NEAR(c.gripper_width, 0.06, 1e-7);
  EXPECT_EQ(c.sequence, 50u);
}

TEST(Controller, SaturatesTheWholeVectorKeepingItsDirection) {
  Rig rig;
  rig.output = raw_for(0.5, 0.5, 0.0, 1.0);
  Command c;
  for (int i = 0; i < 50; ++i) c = rig.tick();
  EXPECT_NEAR(c.camera_linear_velocity.norm(), 0.25, 1e-9);
  EXPECT_NEAR(c.camera_linear_velocity.x(), c.camera_linear_velocity.y(), 1e-12);
}

TEST(Controller, TheFirstTickMovesOnlyAsFarAsTheLimitsAllow) {
  Rig rig;
  rig.output = raw_for(0.25, 0, 0, 1);
  const Command c = rig.tick(0.04);
  // From rest the acceleration can only have grown to max_jerk * dt in one step.
  EXPECT_LE(c.camera_linear_velocity.norm(), 50.0 * 0.04 * 0.04 + 1e-12);
  EXPECT_GT(c.camera_linear_velocity.norm(), 0.0);
}

TEST(Controller, BelowStopSpeedItStopsAndClosesInTheSameTickAndLatches) {
  const ControllerConfig config{.object_width = 0.05};
  Rig rig(config);
  rig.output = raw_for(0.1, 0, 0, 1);
  Command c;
  for (int i = 0; i < 30; ++i) c = rig.tick();
  ASSERT_EQ(c.status, Status::Approaching);
  ASSERT_NEAR(c.gripper_width, 0.08, 1e-12);
  rig.output = raw_for(0.02, 0, 0, 1);  // below 0.025 m/s; width output still "open"
  c = rig.tick(0.04);
  EXPECT_EQ(c.status, Status::Converged);
  EXPECT_STREQ(c.reason, "speed below stop_speed");
  EXPECT_NEAR(c.gripper_width, 0.08 - 0.1 * 0.04, 1e-12);  // closing at its rate, this tick
  EXPECT_GT(c.camera_linear_velocity.norm(), 0.0);                // a ramp, not a jump to zero
  // Latched whatever comes next: fast outputs, no detection, NaN output.
  rig.output = raw_for(0.2, 0, 0, 1);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(rig.tick().status, Status::Converged);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(rig.controller.tick(Observation::none(), 0.04).status, Status::Converged);
  }
  rig.output[0] = std::nanf("");
  for (int i = 0; i < 30; ++i) c = rig.tick();
  EXPECT_EQ(c.status, Status::Converged);
  EXPECT_TRUE(c.camera_linear_velocity.isZero(0.0));
  EXPECT_EQ(c.gripper_width, 0.05);
  EXPECT_TRUE(rig.controller.converged());
  // A bad dt still reports itself, then Converged again.
  EXPECT_EQ(rig.controller.tick(Rig::detection(), -1.0).status, Status::Fault);
  EXPECT_EQ(rig.tick().status, Status::Converged);

  rig.controller.reset();
  rig.output = raw_for(0.1, 0, 0, 1);
  c = rig.tick();
  EXPECT_EQ(c.status, Status::Approaching);
  EXPECT_EQ(c.gripper_width, 0.08);
}

TEST(Controller, APolicysYawRateIsLimitedAndEveryStopRampsItToZero) {
  Rig rig;
  double yaw = 5.0;  // rad/s, past max_yaw_rate
  rig.policy->yaw = [&yaw] { return yaw; };
  const ControllerConfig& c = rig.controller.config();
  Command cmd = rig.tick();
  // The first tick turns only as fast as the acceleration and jerk allow.
  EXPECT_GT(cmd.camera_yaw_rate, 0.0);
  EXPECT_LE(cmd.camera_yaw_rate, c.max_yaw_jerk * 0.04 * 0.04 + 1e-12);
  for (int i = 0; i < 50; ++i) cmd = rig.tick();
  EXPECT_NEAR(cmd.camera_yaw_rate, c.max_yaw_rate, 1e-12);
  // No detection: the turn ramps to zero, as the translation does.
  for (int i = 0; i < 50; ++i) cmd = rig.controller.tick(Observation::none(), 0.04);
  EXPECT_EQ(cmd.status, Status::NoTarget);
  EXPECT_EQ(cmd.camera_yaw_rate, 0.0);
  // A non-finite rate is bad data.
  yaw = kNan;
  cmd = rig.tick();
  EXPECT_EQ(cmd.status, Status::Fault);
  EXPECT_STREQ(cmd.reason, "non-finite network output");
  EXPECT_TRUE(std::isfinite(cmd.camera_yaw_rate));
}

TEST(Controller, ConvergenceWaitsForTheHandToStopTurning) {
  Rig rig;
  double yaw = 0.3;
  rig.policy->yaw = [&yaw] { return yaw; };
  rig.output = raw_for(0.01, 0, 0, 1);  // below stop_speed from the start
  Command c;
  for (int i = 0; i < 20; ++i) c = rig.tick();
  EXPECT_EQ(c.status, Status::Approaching) << "closed while still turning";
  EXPECT_NEAR(c.camera_yaw_rate, 0.3, 1e-12);
  yaw = 0.5 * rig.controller.config().stop_yaw_rate;  // lined up: only a residual turn
  c = rig.tick();
  EXPECT_EQ(c.status, Status::Converged);
  for (int i = 0; i < 50; ++i) c = rig.tick();
  EXPECT_EQ(c.camera_yaw_rate, 0.0);
}

TEST(Controller, StopSpeedZeroNeverConverges) {
  Rig rig(ControllerConfig{.stop_speed = 0.0});
  rig.output = raw_for(0.0, 0, 0, 0.3);
  Command c;
  for (int i = 0; i < 20; ++i) c = rig.tick();
  EXPECT_EQ(c.status, Status::Approaching);
}

// Moves at 0.2 m/s, then feeds `bad` and checks: status, a ramp (not a jump), width held.
void expect_ramp_and_hold(Rig& rig, const std::function<Command()>& bad, Status status,
                          const char* reason) {
  rig.output = raw_for(0.2, 0, 0, 0.5);
  Command c;
  for (int i = 0; i < 40; ++i) c = rig.tick();
  ASSERT_EQ(c.status, Status::Approaching);
  const double speed = c.camera_linear_velocity.norm();
  const double width = c.gripper_width;
  ASSERT_GT(speed, 0.19);
  Command b = bad();
  EXPECT_EQ(b.status, status);
  EXPECT_STREQ(b.reason, reason);
  EXPECT_GT(b.camera_linear_velocity.norm(), 0.5 * speed) << "dropped too fast: a jump";
  EXPECT_LT(b.camera_linear_velocity.norm(), speed);
  EXPECT_EQ(b.gripper_width, width);
  for (int i = 0; i < 40; ++i) b = bad();
  EXPECT_TRUE(b.camera_linear_velocity.isZero(0.0));
  EXPECT_EQ(b.gripper_width, width);
  // Recovers with the next good tick.
  rig.output = raw_for(0.2, 0, 0, 0.5);
  EXPECT_EQ(rig.tick().status, Status::Approaching);
}

TEST(Controller, NoDetectionRampsToZeroAndHoldsTheGripper) {
  Rig rig;
  expect_ramp_and_hold(
      rig, [&] { return rig.controller.tick(Observation::none(), 0.04); }, Status::NoTarget,
      "no detection");
  const cv::Mat empty = cv::Mat::zeros(48, 64, CV_8UC1);
  expect_ramp_and_hold(
      rig, [&] { return rig.controller.tick(Observation::from_mask(empty), 0.04); },
      Status::NoTarget, "no detection: empty mask");
  expect_ramp_and_hold(
      rig,
      [&] {
        return rig.controller.tick(Observation::from_circle({-500, 240}, 20, kImage), 0.04);
      },
      Status::NoTarget, "no detection: out of view");
  expect_ramp_and_hold(
      rig,
      [&] {
        return rig.controller.tick(Observation::from_circle({320, 240}, 0.1, kImage), 0.04);
      },
      Status::NoTarget, "no detection: disc too small");
}

TEST(Controller, BadDataIsAFaultThatRampsToZero) {
  Rig rig;
  expect_ramp_and_hold(
      rig,
      [&] {
        rig.output[1] = std::nanf("");
        return rig.tick();
      },
      Status::Fault, "non-finite network output");
  expect_ramp_and_hold(
      rig,
      [&] {
        rig.output[2] = std::numeric_limits<float>::infinity();
        return rig.tick();
      },
      Status::Fault, "non-finite network output");
  rig.output = raw_for(0.2, 0, 0, 0.5);
  expect_ramp_and_hold(
      rig,
      [&] {
        rig.throw_next = true;
        const Command c = rig.tick();
        rig.throw_next = false;
        return c;
      },
      Status::Fault, "policy failed");
  const cv::Mat nan_image(kSize, kSize, CV_32FC1, cv::Scalar(kNan));
  expect_ramp_and_hold(
      rig, [&] { return rig.controller.tick(Observation::from_iconic(nan_image), 0.04); },
      Status::Fault, "invalid iconic image: not CV_8UC1 or CV_8UC3");
  const cv::Mat wrong_size = cv::Mat::zeros(kSize + 1, kSize + 1, CV_8UC1);
  expect_ramp_and_hold(
      rig, [&] { return rig.controller.tick(Observation::from_iconic(wrong_size), 0.04); },
      Status::Fault, "iconic image is not the model's input size");
  const cv::Mat colour_mask = cv::Mat::zeros(48, 64, CV_8UC3);
  expect_ramp_and_hold(
      rig, [&] { return rig.controller.tick(Observation::from_mask(colour_mask), 0.04); },
      Status::Fault, "invalid mask: not CV_8UC1");
  expect_ramp_and_hold(
      rig,
      [&] {
        return rig.controller.tick(Observation::from_box({kNan, 0, 10, 10}, kImage), 0.04);
      },
      Status::Fault, "invalid detection: non-finite or negative box");
  expect_ramp_and_hold(
      rig,
      [&] {
        return rig.controller.tick(Observation::from_circle({1, 1}, -3, kImage), 0.04);
      },
      Status::Fault, "invalid detection: non-finite or negative circle");
  for (double dt : {0.0, -0.04, kNan, kInf}) {
    expect_ramp_and_hold(
        rig, [&] { return rig.controller.tick(Rig::detection(), dt); }, Status::Fault,
        "dt not finite or <= 0");
  }
}

TEST(Controller, WidthOutputsOutsideTheTrainingRangeAreClamped) {
  Rig rig(ControllerConfig{.object_width = 0.04});
  rig.output = raw_for(0.1, 0, 0, 1.7);
  Command c;
  for (int i = 0; i < 50; ++i) c = rig.tick();
  EXPECT_EQ(c.gripper_width, 0.08);
  rig.output = raw_for(0.1, 0, 0, -0.4);
  for (int i = 0; i < 50; ++i) c = rig.tick();
  EXPECT_NEAR(c.gripper_width, 0.04, 1e-12);
}

TEST(Controller, GivesThePolicyTheSameDiscForAMaskABoxAndACircle) {
  Rig rig;
  cv::Mat mask = cv::Mat::zeros(480, 640, CV_8UC1);
  cv::circle(mask, {300, 200}, 50, cv::Scalar(255), cv::FILLED);
  const std::optional<vision::Circle> measured = vision::circle_from_mask(mask);
  ASSERT_TRUE(measured);
  rig.controller.tick(Observation::from_mask(mask), 0.04);
  const cv::Mat from_mask = rig.controller.last_input().clone();
  rig.controller.tick(Observation::from_circle(measured->centre, measured->radius, kImage), 0.04);
  EXPECT_EQ(cv::norm(from_mask, rig.controller.last_input(), cv::NORM_INF), 0.0);
  const double r = measured->radius;
  rig.controller.tick(
      Observation::from_box({measured->centre.x - r, measured->centre.y - r, 2 * r, 2 * r}, kImage),
      0.04);
  EXPECT_EQ(cv::norm(from_mask, rig.controller.last_input(), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(from_mask), 0);
}

TEST(Controller, AcceptsIconicImagesWithEitherChannelCount) {
  Rig rig(ControllerConfig{}, 3);
  const vision::IconicImage icon =
      vision::iconic_from_circle({{320, 240}, 60}, kImage, vision::IconicConfig{.size = kSize});
  ASSERT_EQ(icon.image.channels(), 1);
  EXPECT_EQ(rig.controller.tick(Observation::from_iconic(icon.image), 0.04).status,
            Status::Approaching);
  EXPECT_EQ(rig.controller.last_input().channels(), 3);
  EXPECT_EQ(rig.controller.last_input().at<cv::Vec3b>(kSize / 2, kSize / 2)[2], 255);
}

TEST(Controller, SetTargetRefusesAnObservationWithoutADetection) {
  Rig rig;
  EXPECT_THROW(rig.controller.set_target(Observation::none()), ConfigError);
  EXPECT_THROW(rig.controller.set_target(Observation::from_circle({-900, 0}, 5, kImage)),
               ConfigError);
  EXPECT_NO_THROW(rig.controller.set_target(Rig::detection()));
  EXPECT_EQ(rig.policy->targets_set, 2);
}

TEST(Controller, AMovedFromControllerFaultsInsteadOfCrashing) {
  Rig rig;
  Controller moved = std::move(rig.controller);
  EXPECT_EQ(rig.controller.tick(Rig::detection(), 0.04).status, Status::Fault);
  EXPECT_EQ(moved.tick(Rig::detection(), 0.04).status, Status::Approaching);
}

TEST(Status, HasShortNames) {
  EXPECT_STREQ(to_string(Status::Approaching), "approaching");
  EXPECT_STREQ(to_string(Status::Converged), "converged");
  EXPECT_STREQ(to_string(Status::NoTarget), "no target");
  EXPECT_STREQ(to_string(Status::Fault), "fault");
}

}  // namespace
}  // namespace seegrasp::control
