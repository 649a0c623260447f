// Property tests: long random sequences of observations, network outputs and time steps through
// Controller::tick, checking on every tick what the contract promises (limit_checker.hpp says
// exactly what is measured). SEEGRASP_PROPERTY_SCALE=<n> runs n times as many sequences.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "fake_policy.hpp"
#include "limit_checker.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/core/rng.hpp"

namespace seegrasp::control {
namespace {

using testing::FakePolicy;
using testing::LimitChecker;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kSize = 32;

int scale() {
  const char* s = std::getenv("SEEGRASP_PROPERTY_SCALE");
  return s ? std::max(1, std::atoi(s)) : 1;
}

double log_uniform(Rng& rng, double lo, double hi) {
  return std::exp(rng.uniform(std::log(lo), std::log(hi)));
}

// Ready-made observations that allocate (iconic images, masks), shared by all sequences.
struct Library {
  std::vector<Observation> items;
  Library() {
    cv::Mat empty = cv::Mat::zeros(48, 64, CV_8UC1);
    cv::Mat blob = empty.clone();
    cv::circle(blob, {20, 30}, 9, cv::Scalar(255), cv::FILLED);
    cv::Mat edge = empty.clone();
    cv::circle(edge, {63, 0}, 5, cv::Scalar(1), cv::FILLED);
    items.push_back(Observation::from_mask(empty));  // no detection
    items.push_back(Observation::from_mask(blob));
    items.push_back(Observation::from_mask(edge));
    items.push_back(Observation::from_mask(cv::Mat::zeros(48, 64, CV_16UC1)));  // wrong type
    items.push_back(Observation::from_mask(cv::Mat()));                         // 0x0
    cv::Mat nan_image(kSize, kSize, CV_32FC1, cv::Scalar(kNan));
    items.push_back(Observation::from_iconic(nan_image));  // NaN image: wrong type
    items.push_back(Observation::from_iconic(cv::Mat(kSize, kSize, CV_8UC1, cv::Scalar(255))));
    items.push_back(Observation::from_iconic(cv::Mat::zeros(kSize, kSize, CV_8UC3)));
    items.push_back(Observation::from_iconic(cv::Mat::zeros(kSize, 2 * kSize, CV_8UC1)));
  }
};

Observation random_observation(Rng& rng, const Library& library) {
  const cv::Size image(640, 480);
  const double u = rng.uniform();
  if (u < 0.45) {
    return Observation::from_circle({rng.uniform(-100, 740), rng.uniform(-100, 580)},
                                    rng.uniform(0, 300), image);
  }
  if (u < 0.6) {
    return Observation::from_box(
        {rng.uniform(-50, 640), rng.uniform(-50, 480), rng.uniform(0, 300), rng.uniform(0, 300)},
        image);
  }
  if (u < 0.75) return library.items[rng.below(library.items.size())];
  if (u < 0.8) {
    const double bad[] = {kNan, kInf, -kInf, -5.0};
    return Observation::from_circle({320, bad[rng.below(4)]}, bad[rng.below(4)], image);
  }
  if (u < 0.83) return Observation::from_circle({320, 240}, 50, cv::Size(0, 0));
  return Observation::none();
}

// The fake network: scripted per sequence to stress different things.
struct Network {
  enum Mode { Uniform, Walk, NearStop } mode;
  std::array<float, 4> state{0.5f, 0.5f, 0.5f, 1.0f};
  Rng rng;
  bool fail_next = false;

  std::array<float, 4> next() {
    if (fail_next) throw std::runtime_error("network failure");
    const double u = rng.uniform();
    std::array<float, 4> out{};
    for (int i = 0; i < 4; ++i) {
      switch (mode) {
        case Uniform:
          state[i] = static_cast<float>(rng.uniform(-0.3, 1.3));
          break;
        case Walk:
          state[i] = static_cast<float>(std::clamp(state[i] + 0.05 * rng.normal(), -0.2, 1.2));
          break;
        case NearStop:  // raw 0.5 is zero velocity under test_normalization()
          state[i] = static_cast<float>(0.5 + 0.03 * rng.normal());
          break;
      }
      out[i] = state[i];
    }
    if (u < 0.01)
      out[rng.below(4)] = std::numeric_limits<float>::quiet_NaN();
    else if (u < 0.015)
      out[rng.below(4)] = std::numeric_limits<float>::infinity();
    else if (u < 0.02)
      out[rng.below(4)] = 1e30f;
    return out;
  }
};

struct Totals {
  std::uint64_t ticks = 0, violations = 0, converged = 0, faults = 0, no_target = 0;
  double speed = 0, accel = 0, jerk = 0, yaw_rate = 0, yaw_accel = 0, yaw_jerk = 0;
};

void run_sequence(int index, const Library& library, Totals& totals) {
  Rng rng = Rng::for_item(2024, index);
  ControllerConfig config;
  config.max_speed = log_uniform(rng, 0.05, 1.5);
  config.max_accel = log_uniform(rng, 0.2, 12.0);
  config.max_jerk = log_uniform(rng, 5.0, 6000.0);
  config.stop_speed = rng.uniform() < 0.2 ? 0.0 : rng.uniform(0.0, 0.5 * config.max_speed);
  const double max_width = rng.uniform(0.02, 0.2);
  config.max_width = max_width;
  config.object_width = rng.uniform(0.0, max_width);
  config.max_width_speed = log_uniform(rng, 0.01, 1.0);
  config.period_s = rng.uniform(0.01, 0.1);
  config.stale_after_s = rng.uniform() < 0.3 ? 0.0 : config.period_s * rng.uniform(1.5, 10.0);
  config.max_yaw_rate = log_uniform(rng, 0.1, 2.5);
  config.max_yaw_accel = log_uniform(rng, 0.5, 25.0);
  config.max_yaw_jerk = log_uniform(rng, 10.0, 12500.0);
  config.stop_yaw_rate = rng.uniform(0.0, 0.5 * config.max_yaw_rate);

  Network network{static_cast<Network::Mode>(rng.below(3)), {}, Rng::for_item(99, index)};
  auto policy = std::make_unique<FakePolicy>(kSize, 1 + 2 * static_cast<int>(rng.below(2)),
                                             [&network](const cv::Mat&) { return network.next(); });
  policy->trained_for.reset();  // the random max_width decides
  // Half the sequences turn the hand: rates beyond the limit, reversals, near zero, NaN.
  Rng yaw_rng = Rng::for_item(98, index);
  if (rng.uniform() < 0.5) {
    policy->yaw = [&yaw_rng, &config] {
      const double u = yaw_rng.uniform();
      if (u < 0.01) return kNan;
      if (u < 0.3) return (yaw_rng.uniform() < 0.5 ? -3.0 : 3.0) * config.max_yaw_rate;
      if (u < 0.5) return 0.5 * config.stop_yaw_rate * yaw_rng.normal();
      return yaw_rng.normal() * config.max_yaw_rate;
    };
  }
  Controller controller(std::move(policy), config);
  LimitChecker check(config.max_speed, config.max_accel, config.max_jerk);
  LimitChecker yaw_check(config.max_yaw_rate, config.max_yaw_accel, config.max_yaw_jerk);

  double width = max_width;
  bool latched = false;
  int gap = 0;  // ticks left in a no-detection gap
  const int ticks = 2500;
  for (int k = 0; k < ticks; ++k) {
    // Observation: random, with gaps of several ticks without detection.
    if (gap == 0 && rng.uniform() < 0.02) gap = 1 + static_cast<int>(rng.below(40));
    const Observation obs = gap > 0 ? Observation::none() : random_observation(rng, library);
    if (gap > 0) --gap;
    // Time step: jitter, unusable values, and long stalls.
    double dt = config.period_s * rng.uniform(0.5, 1.5);
    const double u = rng.uniform();
    if (u < 0.01)
      dt = 0.0;
    else if (u < 0.02)
      dt = -config.period_s;
    else if (u < 0.025)
      dt = kNan;
    else if (u < 0.03)
      dt = kInf;
    else if (u < 0.04)
      dt = rng.uniform(0.2, 3.0);
    network.fail_next = rng.uniform() < 0.005;

    const Command c = controller.tick(obs, dt);
    const double h = dt > 0 && std::isfinite(dt) ? dt : config.period_s;

    const std::string problem = check.add(c.camera_linear_velocity, h);
    ASSERT_TRUE(problem.empty()) << "sequence " << index << " tick " << k << ": " << problem;
    const std::string yaw_problem = yaw_check.add(Eigen::Vector3d(0, 0, c.camera_yaw_rate), h);
    ASSERT_TRUE(yaw_problem.empty())
        << "sequence " << index << " tick " << k << ": yaw " << yaw_problem;
    ASSERT_TRUE(std::isfinite(c.gripper_width));
    ASSERT_GE(c.gripper_width, 0.0);
    ASSERT_LE(c.gripper_width, config.max_width);
    ASSERT_LE(std::abs(c.gripper_width - width), config.max_width_speed * h * (1 + 1e-9) + 1e-15)
        << "sequence " << index << " tick " << k;
    ASSERT_TRUE(c.reason != nullptr && c.reason[0] != '\0');
    ASSERT_EQ(c.sequence, static_cast<std::uint64_t>(k + 1));
    if (latched) {
      ASSERT_TRUE(c.status == Status::Converged || c.status == Status::Fault)
          << "the Converged latch broke at sequence " << index << " tick " << k;
    }
    if (c.status == Status::Converged) latched = true;
    if (c.status == Status::NoTarget || (c.status == Status::Fault && !latched)) {
      ASSERT_EQ(c.gripper_width, width) << "the gripper must hold";
    }
    if (c.status == Status::Converged) ++totals.converged;
    if (c.status == Status::Fault) ++totals.faults;
    if (c.status == Status::NoTarget) ++totals.no_target;
    width = c.gripper_width;
    // A new approach, as an integrator starts one: after convergence, once at rest.
    if (latched && c.camera_linear_velocity.isZero(0.0) && c.camera_yaw_rate == 0.0 &&
        rng.uniform() < 0.05) {
      controller.reset();
      check.restart();
      yaw_check.restart();
      latched = false;
      width = max_width;
    }
  }
  totals.ticks += check.samples;
  totals.violations += check.violations;
  totals.speed = std::max(totals.speed, check.max_speed_ratio);
  totals.accel = std::max(totals.accel, check.max_accel_ratio);
  totals.jerk = std::max(totals.jerk, check.max_jerk_ratio);
  totals.yaw_rate = std::max(totals.yaw_rate, yaw_check.max_speed_ratio);
  totals.yaw_accel = std::max(totals.yaw_accel, yaw_check.max_accel_ratio);
  totals.yaw_jerk = std::max(totals.yaw_jerk, yaw_check.max_jerk_ratio);
  totals.violations += yaw_check.violations;
}

TEST(ControllerProperty, LimitsHoldAndOutputStaysFiniteOverLongRandomSequences) {
  const Library library;
  Totals totals;
  const int sequences = 400 * scale();
  for (int i = 0; i < sequences; ++i) {
    run_sequence(i, library, totals);
    if (HasFatalFailure()) return;
  }
  EXPECT_EQ(totals.violations, 0u);
  std::printf(
      "[ controller ] %llu ticks in %d sequences, 0 limit violations (peak speed %.9f, accel "
      "%.9f, jerk %.9f of the limits); %llu Converged, %llu NoTarget, %llu Fault ticks\n",
      static_cast<unsigned long long>(totals.ticks), sequences, totals.speed, totals.accel,
      totals.jerk, static_cast<unsigned long long>(totals.converged),
      static_cast<unsigned long long>(totals.no_target),
      static_cast<unsigned long long>(totals.faults));
  // The random sequences do reach every status and push against every limit.
  EXPECT_GT(totals.converged, 0u);
  EXPECT_GT(totals.no_target, 0u);
  EXPECT_GT(totals.faults, 0u);
  EXPECT_GT(totals.speed, 0.99);
  EXPECT_GT(totals.accel, 0.99);
  EXPECT_GT(totals.jerk, 0.99);
  std::printf("[ controller ] yaw: peak rate %.9f, accel %.9f, jerk %.9f of the limits\n",
              totals.yaw_rate, totals.yaw_accel, totals.yaw_jerk);
  EXPECT_GT(totals.yaw_rate, 0.99);
  EXPECT_GT(totals.yaw_accel, 0.99);
  EXPECT_GT(totals.yaw_jerk, 0.99);
}

}  // namespace
}  // namespace seegrasp::control
