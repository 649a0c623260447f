#include "seegrasp/control/command_filter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>

#include "fake_policy.hpp"
#include "limit_checker.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"

namespace seegrasp::control {
namespace {

using testing::LimitChecker;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
const Eigen::Matrix3d kIdentity = Eigen::Matrix3d::Identity();
// The defaults with a resolved gripper opening, as Controller::config() hands them on.
const ControllerConfig kConfig{.max_width = 0.08};

int scale() {
  const char* s = std::getenv("SEEGRASP_PROPERTY_SCALE");
  return s ? std::max(1, std::atoi(s)) : 1;
}

Command command(double vx, double vy, double vz, std::uint64_t sequence, double yaw_rate = 0.0) {
  Command c;
  c.camera_linear_velocity = Eigen::Vector3d(vx, vy, vz);
  c.camera_yaw_rate = yaw_rate;
  c.gripper_width = 0.07;
  c.status = Status::Approaching;
  c.reason = "following the network";
  c.sequence = sequence;
  return c;
}

// The same command as a 25 Hz stream sampled at 1 kHz step `i`: a new sequence number every 40.
Command stream(double vx, double vy, double vz, int i, std::uint64_t first = 1) {
  return command(vx, vy, vz, first + static_cast<std::uint64_t>(i / 40));
}

Eigen::Matrix3d random_rotation(Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  return q.normalized().toRotationMatrix();
}

TEST(CommandFilter, RefusesAnInvalidConfig) {
  EXPECT_THROW(CommandFilter(ControllerConfig{.max_jerk = 0, .max_width = 0.08}), ConfigError);
}

// 0 means "the model's opening", which only the Controller knows; the filter would otherwise
// report a closed gripper before the first command.
TEST(CommandFilter, RefusesAnUnresolvedMaxWidthPointingToTheControllersConfig) {
  try {
    CommandFilter filter(ControllerConfig{});
    ADD_FAILURE() << "accepted max_width = 0";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("max_width"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Controller::config()"), std::string::npos) << e.what();
  }
  const CommandFilter filter(kConfig);
  EXPECT_EQ(filter.last().gripper_width, 0.08);
}

TEST(CommandFilter, HoldsOnLibfrankasZeroFirstPeriodAndWaitsForACommand) {
  CommandFilter filter(kConfig);
  FilteredCommand out = filter.update(Command{}, kIdentity, 0.0);
  EXPECT_TRUE(out.base_linear_velocity.isZero(0.0));
  EXPECT_TRUE(out.at_rest);
  out = filter.update(Command{}, kIdentity, 1e-3);
  EXPECT_EQ(out.status, Status::NoTarget);
  EXPECT_STREQ(out.reason, "no command yet");
  EXPECT_EQ(out.gripper_width, 0.08);
}

TEST(CommandFilter, ReachesTheCommandRotatedIntoTheBaseFrame) {
  CommandFilter filter(kConfig);
  // Tool x is base y, tool y is base -x (a 90 degree turn about z).
  Eigen::Matrix3d base_R_camera;
  base_R_camera << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  FilteredCommand out;
  for (int i = 0; i < 1000; ++i) out = filter.update(stream(0.1, 0, 0.05, i), base_R_camera, 1e-3);
  EXPECT_LT((out.base_linear_velocity - Eigen::Vector3d(0, 0.1, 0.05)).norm(), 1e-12);
  EXPECT_EQ(out.status, Status::Approaching);
  EXPECT_EQ(out.gripper_width, 0.07);
  EXPECT_FALSE(out.limited);
}

TEST(CommandFilter, InterpolatesA25HzStepIntoARampOverOnePeriod) {
  CommandFilter filter(kConfig);
  FilteredCommand out;
  for (int i = 0; i < 160; ++i) out = filter.update(command(0.05, 0, 0, 1), kIdentity, 1e-3);
  ASSERT_NEAR(out.base_linear_velocity.x(), 0.05, 1e-12);
  // A new command 0.02 m/s higher: the output rises steadily, not in a step.
  double previous = out.base_linear_velocity.x();
  for (int i = 0; i < 20; ++i) {
    out = filter.update(command(0.07, 0, 0, 2), kIdentity, 1e-3);
    EXPECT_GE(out.base_linear_velocity.x(), previous);
    EXPECT_LE(out.base_linear_velocity.x() - previous, 2.0 * 1e-3 + 1e-12);  // max_accel * dt
    previous = out.base_linear_velocity.x();
  }
  EXPECT_GT(previous, 0.05);
  EXPECT_LT(previous, 0.07);
  for (int i = 0; i < 180; ++i) out = filter.update(command(0.07, 0, 0, 2), kIdentity, 1e-3);
  EXPECT_NEAR(out.base_linear_velocity.x(), 0.07, 1e-12);
}

TEST(CommandFilter, DecaysAStaleCommandToZeroAndResumesWithANewOne) {
  CommandFilter filter(ControllerConfig{.max_width = 0.08, .stale_after_s = 0.1});
  FilteredCommand out;
  for (int i = 0; i < 100; ++i) out = filter.update(command(0.1, 0, 0, 1), kIdentity, 1e-3);
  EXPECT_EQ(out.status, Status::Approaching);
  EXPECT_NEAR(out.base_linear_velocity.x(), 0.1, 1e-12);
  // The same sequence number for longer than stale_after: stale.
  int steps = 0;
  while (!out.at_rest && steps < 2000) {
    out = filter.update(command(0.1, 0, 0, 1), kIdentity, 1e-3);
    ++steps;
  }
  EXPECT_EQ(out.status, Status::Fault);
  EXPECT_STREQ(out.reason, "stale command");
  EXPECT_TRUE(out.base_linear_velocity.isZero(0.0));
  EXPECT_LT(steps, 400);
  for (int i = 0; i < 300; ++i) out = filter.update(stream(0.1, 0, 0, i, 2), kIdentity, 1e-3);
  EXPECT_EQ(out.status, Status::Approaching);
  EXPECT_NEAR(out.base_linear_velocity.x(), 0.1, 1e-12);
}

TEST(CommandFilter, NeverGoesStaleWhenStaleAfterIsZero) {
  CommandFilter filter(ControllerConfig{.max_width = 0.08, .stale_after_s = 0.0});
  FilteredCommand out;
  for (int i = 0; i < 3000; ++i) out = filter.update(command(0.1, 0, 0, 1), kIdentity, 1e-3);
  EXPECT_EQ(out.status, Status::Approaching);
  EXPECT_NEAR(out.base_linear_velocity.x(), 0.1, 1e-12);
}

TEST(CommandFilter, RampsDownOnBadRotationsCommandsAndTimeSteps) {
  Eigen::Matrix3d scaled = 2.0 * kIdentity;
  Eigen::Matrix3d mirrored = kIdentity;
  mirrored(2, 2) = -1;
  Eigen::Matrix3d nan_rotation = kIdentity;
  nan_rotation(0, 1) = kNan;
  struct Case {
    Command c;
    Eigen::Matrix3d r;
    double dt;
    const char* reason;
  };
  const Case cases[] = {
      {command(0.1, 0, 0, 1), scaled, 1e-3, "rotation not finite or not orthonormal"},
      {command(0.1, 0, 0, 1), mirrored, 1e-3, "rotation not finite or not orthonormal"},
      {command(0.1, 0, 0, 1), nan_rotation, 1e-3, "rotation not finite or not orthonormal"},
      {command(kNan, 0, 0, 2), kIdentity, 1e-3, "command not finite"},
      {command(0.1, 0, 0, 1), kIdentity, -1e-3, "time step not finite or negative"},
      {command(0.1, 0, 0, 1), kIdentity, kNan, "time step not finite or negative"},
  };
  for (const Case& bad : cases) {
    CommandFilter filter(kConfig);
    FilteredCommand out;
    for (int i = 0; i < 150; ++i) out = filter.update(command(0.1, 0, 0, 1), kIdentity, 1e-3);
    const double before = out.base_linear_velocity.norm();
    ASSERT_NEAR(before, 0.1, 1e-12);
    out = filter.update(bad.c, bad.r, bad.dt);
    EXPECT_EQ(out.status, Status::Fault);
    EXPECT_STREQ(out.reason, bad.reason);
    EXPECT_GT(out.base_linear_velocity.norm(), before - 2.0 * 1e-3 - 1e-12) << bad.reason;
    for (int i = 0; i < 500; ++i) out = filter.update(bad.c, bad.r, bad.dt);
    EXPECT_TRUE(out.at_rest) << bad.reason;
  }
}

TEST(CommandFilter, TurnsTheYawRateAboutTheOpticalAxisIntoTheBaseFrame) {
  Rng rng(8);
  const Eigen::Matrix3d base_R_camera = random_rotation(rng);
  CommandFilter filter(kConfig);
  FilteredCommand out;
  for (int i = 0; i < 1000; ++i)
    out = filter.update(command(0.05, 0, 0, 1 + i / 40, -0.5), base_R_camera, 1e-3);
  EXPECT_EQ(out.status, Status::Approaching);
  EXPECT_LT((out.base_angular_velocity - base_R_camera.col(2) * -0.5).norm(), 1e-12);
  EXPECT_LT((out.base_linear_velocity - base_R_camera.col(0) * 0.05).norm(), 1e-12);
  // Above max_yaw_rate it saturates, the sign kept.
  for (int i = 1000; i < 2000; ++i)
    out = filter.update(command(0.05, 0, 0, 1 + i / 40, 5.0), base_R_camera, 1e-3);
  EXPECT_NEAR(out.base_angular_velocity.dot(base_R_camera.col(2)), kConfig.max_yaw_rate, 1e-12);
  EXPECT_TRUE(out.limited);
  // A stop (any status but Approaching) brakes the rotation to rest as it does the translation.
  Command stop = command(0.05, 0, 0, 100, 5.0);
  stop.status = Status::NoTarget;
  for (int i = 0; i < 1000 && !out.at_rest; ++i) out = filter.update(stop, base_R_camera, 1e-3);
  EXPECT_TRUE(out.at_rest);
  EXPECT_EQ(out.base_angular_velocity.norm(), 0.0);
}

TEST(CommandFilter, ANonFiniteYawRateIsAFaultThatRampsTheRotationDown) {
  CommandFilter filter(kConfig);
  FilteredCommand out;
  for (int i = 0; i < 300; ++i)
    out = filter.update(command(0, 0, 0, 1 + i / 40, 0.4), kIdentity, 1e-3);
  ASSERT_NEAR(out.base_angular_velocity.z(), 0.4, 1e-12);
  out = filter.update(command(0, 0, 0, 100, kNan), kIdentity, 1e-3);
  EXPECT_EQ(out.status, Status::Fault);
  EXPECT_STREQ(out.reason, "command not finite");
  EXPECT_TRUE(out.base_angular_velocity.allFinite());
  // No jump: one step changes the rate by at most max_yaw_accel * dt.
  EXPECT_GT(out.base_angular_velocity.z(), 0.4 - kConfig.max_yaw_accel * 1e-3 - 1e-12);
  for (int i = 0; i < 1000; ++i) out = filter.update(command(0, 0, 0, 100, kNan), kIdentity, 1e-3);
  EXPECT_TRUE(out.at_rest);
  EXPECT_EQ(out.base_angular_velocity.norm(), 0.0);
}

// Random 25 Hz commands (reversals at full speed, NaN commands, silent stale spells), random and
// jumping rotations, 1 kHz time steps with jitter and lost cycles: the base-frame output obeys
// the limits on every step.
TEST(CommandFilterProperty, NeverJumpsOnRandomCommandsRotationsAndTimeSteps) {
  std::uint64_t total = 0;
  double speed = 0, accel = 0, jerk = 0, yaw_rate = 0, yaw_accel = 0, yaw_jerk = 0;
  const int sequences = 100 * scale();
  for (int s = 0; s < sequences; ++s) {
    Rng rng = Rng::for_item(31, s);
    ControllerConfig config = kConfig;
    config.max_speed = std::exp(rng.uniform(std::log(0.05), std::log(1.5)));
    config.max_accel = std::exp(rng.uniform(std::log(0.2), std::log(12.0)));
    config.max_jerk = std::exp(rng.uniform(std::log(5.0), std::log(6000.0)));
    config.max_yaw_rate = std::exp(rng.uniform(std::log(0.1), std::log(2.5)));
    config.max_yaw_accel = std::exp(rng.uniform(std::log(0.5), std::log(25.0)));
    config.max_yaw_jerk = std::exp(rng.uniform(std::log(10.0), std::log(12500.0)));
    config.stale_after_s = rng.uniform() < 0.3 ? 0.0 : rng.uniform(0.05, 0.5);
    CommandFilter filter(config);
    LimitChecker check(config.max_speed, config.max_accel, config.max_jerk);
    LimitChecker yaw_check(config.max_yaw_rate, config.max_yaw_accel, config.max_yaw_jerk);
    Command latest;
    std::uint64_t sequence = 0;
    double next_command = 0.0, now = 0.0, silent_until = 0.0;
    Eigen::Matrix3d rotation = random_rotation(rng);
    for (int k = 0; k < 10000; ++k) {
      double dt = 1e-3 * (rng.uniform() < 0.02 ? static_cast<double>(1 + rng.below(3)) : 1.0);
      dt *= rng.uniform(0.5, 1.5);
      now += dt;
      if (rng.uniform() < 0.0005) silent_until = now + rng.uniform(0.0, 1.0);
      if (now >= next_command && now >= silent_until) {
        next_command = now + 0.04 * rng.uniform(0.7, 1.3);
        const double u = rng.uniform();
        Eigen::Vector3d v;
        if (u < 0.3) {
          v = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized() *
              config.max_speed * 2.0;
        } else if (u < 0.5) {
          v = -latest.camera_linear_velocity;
        } else if (u < 0.52) {
          v = Eigen::Vector3d(kNan, 0, 0);
        } else {
          v = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 0.3 * config.max_speed;
        }
        const double w = rng.uniform();
        const double yaw = w < 0.3    ? (rng.uniform() < 0.5 ? -2.0 : 2.0) * config.max_yaw_rate
                           : w < 0.5  ? -latest.camera_yaw_rate
                           : w < 0.52 ? kNan
                                      : rng.normal() * 0.3 * config.max_yaw_rate;
        latest = command(v.x(), v.y(), v.z(), ++sequence, yaw);
      }
      const double r = rng.uniform();
      if (r < 0.001)
        rotation = random_rotation(rng);  // a jump
      else if (r < 0.0015)
        rotation(0, 0) = kNan;  // garbage, until the next jump
      else if (r < 0.3 && rotation.allFinite()) {
        // Slow turning, as the arm's orientation drifts.
        rotation = rotation * Eigen::AngleAxisd(0.001, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      }
      const FilteredCommand out = filter.update(latest, rotation, dt);
      const std::string problem = check.add(out.base_linear_velocity, dt);
      ASSERT_TRUE(problem.empty()) << "sequence " << s << " step " << k << ": " << problem;
      const std::string yaw_problem = yaw_check.add(out.base_angular_velocity, dt);
      ASSERT_TRUE(yaw_problem.empty())
          << "sequence " << s << " step " << k << ": rotation " << yaw_problem;
    }
    total += check.samples;
    speed = std::max(speed, check.max_speed_ratio);
    accel = std::max(accel, check.max_accel_ratio);
    jerk = std::max(jerk, check.max_jerk_ratio);
    yaw_rate = std::max(yaw_rate, yaw_check.max_speed_ratio);
    yaw_accel = std::max(yaw_accel, yaw_check.max_accel_ratio);
    yaw_jerk = std::max(yaw_jerk, yaw_check.max_jerk_ratio);
  }
  std::printf(
      "[ filter ] %llu 1 kHz steps, 0 limit violations (peak speed %.9f, accel %.9f, "
      "jerk %.9f of the limits; rotation %.9f, %.9f, %.9f)\n",
      static_cast<unsigned long long>(total), speed, accel, jerk, yaw_rate, yaw_accel, yaw_jerk);
  // The random commands reach every limit, so the bounds are tested where they bind.
  for (double peak : {speed, accel, jerk, yaw_rate, yaw_accel, yaw_jerk}) EXPECT_GT(peak, 0.99);
}

// The whole chain as an integrator runs it: a Controller on random observations at ~25 Hz, the
// filter at 1 kHz in between. Neither output ever breaks the limits.
TEST(CommandFilterProperty, FedByARandomControllerNeverJumps) {
  std::uint64_t total = 0, ticks = 0;
  const int sequences = 20 * scale();
  for (int s = 0; s < sequences; ++s) {
    Rng rng = Rng::for_item(77, s);
    const ControllerConfig config;
    auto policy = std::make_unique<testing::FakePolicy>(32, 1, [&rng](const cv::Mat&) {
      std::array<float, 4> out{};
      for (float& x : out) x = static_cast<float>(rng.uniform(-0.2, 1.2));
      if (rng.uniform() < 0.01) out[0] = std::nanf("");
      return out;
    });
    Controller controller(std::move(policy), config);
    CommandFilter filter(controller.config());
    LimitChecker check(config.max_speed, config.max_accel, config.max_jerk);
    Command latest;
    double until_tick = 0.0;
    for (int k = 0; k < 20000; ++k) {
      const double dt = 1e-3 * rng.uniform(0.8, 1.2);
      until_tick -= dt;
      if (until_tick <= 0.0) {
        const double tick_dt = 0.04 * rng.uniform(0.8, 1.2);
        until_tick = rng.uniform() < 0.01 ? 0.5 : tick_dt;  // now and then a late frame
        const Observation obs =
            rng.uniform() < 0.2
                ? Observation::none()
                : Observation::from_circle({rng.uniform(0, 640), rng.uniform(0, 480)},
                                           rng.uniform(5, 100), {640, 480});
        latest = controller.tick(obs, tick_dt);
        ++ticks;
      }
      const FilteredCommand out = filter.update(latest, kIdentity, dt);
      const std::string problem = check.add(out.base_linear_velocity, dt);
      ASSERT_TRUE(problem.empty()) << "sequence " << s << " step " << k << ": " << problem;
    }
    total += check.samples;
  }
  std::printf("[ pipeline ] %llu 1 kHz steps fed by %llu controller ticks, 0 limit violations\n",
              static_cast<unsigned long long>(total), static_cast<unsigned long long>(ticks));
}

}  // namespace
}  // namespace seegrasp::control
