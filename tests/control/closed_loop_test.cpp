// The controller in a loop, as an integrator runs it: a point-mass "arm" that follows the 1 kHz
// filter's velocity exactly, a camera at 25 Hz, a policy that sees the true displacement (an
// expert field like the one the network is trained on, in place of a network), and a compute
// latency between a frame and its command. With the default limits the loop must converge
// without oscillating and close the gripper on the way.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <utility>

#include "fake_policy.hpp"
#include "limit_checker.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"

namespace seegrasp::control {
namespace {

struct Result {
  bool converged = false;
  double converge_time = 0.0;      // s
  double final_error = 0.0;        // m
  double width_at_converge = 0.0;  // m
  double final_width = 0.0;        // m
  bool at_rest = false;
  std::uint64_t violations = 0;
};

// A field with the shape of the expert's (docs/expert.md): sqrt(2 a d) far away, k d near.
std::array<float, 4> field(const Eigen::Vector3d& to_goal) {
  const double a = 0.3, k = 16.0;
  const double d = to_goal.norm();
  const double speed = std::min({0.5, std::sqrt(2 * a * d), k * d});
  const Eigen::Vector3d v =
      d > 0 ? Eigen::Vector3d(to_goal * (speed / d)) : Eigen::Vector3d::Zero();
  const double d_close = 2 * a / (k * k);
  const double fraction =
      std::clamp((std::sqrt(2 * d / a) - std::sqrt(2 * d_close / a)) / 1.0, 0.0, 1.0);
  return testing::raw_for(v.x(), v.y(), v.z(), fraction);
}

Result run(const Eigen::Vector3d& start, double latency) {
  const ControllerConfig given;      // the defaults; max_width from the policy's setup
  Eigen::Vector3d position = start;  // m, camera relative to its grasp pose (base frame)
  Eigen::Vector3d seen = start;      // what the last frame showed
  auto policy = std::make_unique<testing::FakePolicy>(
      32, 1, [&seen](const cv::Mat&) { return field(-seen); });
  Controller controller(std::move(policy), given);
  const ControllerConfig& config = controller.config();
  CommandFilter filter(config);
  testing::LimitChecker check(config.max_speed, config.max_accel, config.max_jerk);
  const Eigen::Matrix3d base_R_camera = Eigen::Matrix3d::Identity();

  Result r;
  Command available;
  std::deque<std::pair<double, Command>> in_flight;  // (ready time, command)
  double next_frame = 0.0;
  const double dt = 1e-3;
  for (int step = 0; step < 8000; ++step) {
    const double t = step * dt;
    if (t >= next_frame - 1e-9) {
      seen = position;  // the frame's capture
      in_flight.emplace_back(
          t + latency,
          controller.tick(Observation::from_circle({320, 240}, 60, {640, 480}), config.period_s));
      next_frame += config.period_s;
    }
    while (!in_flight.empty() && in_flight.front().first <= t + 1e-9) {
      available = in_flight.front().second;
      in_flight.pop_front();
    }
    const FilteredCommand out = filter.update(available, base_R_camera, dt);
    if (!check.add(out.base_linear_velocity, dt).empty()) ++r.violations;
    position += out.base_linear_velocity * dt;
    if (!r.converged && available.status == Status::Converged) {
      r.converged = true;
      r.converge_time = t;
      r.width_at_converge = available.gripper_width;
    }
    r.at_rest = out.at_rest;
    r.final_width = out.gripper_width;
  }
  r.final_error = position.norm();
  return r;
}

TEST(ClosedLoop, ConvergesToTheGraspAndClosesOnTheWayWithTheDefaultLimits) {
  const Eigen::Vector3d starts[] = {
      {0.0, 0.0, 0.25}, {0.19, 0.0, 0.25}, {-0.1, 0.15, 0.3}, {0.05, -0.05, 0.05}};
  for (const Eigen::Vector3d& start : starts) {
    for (double latency : {0.0, 0.02, 0.04}) {
      const Result r = run(start, latency);
      SCOPED_TRACE(::testing::Message()
                   << "start " << start.transpose() << ", latency " << latency);
      EXPECT_TRUE(r.converged);
      EXPECT_LT(r.converge_time, 5.0);
      // The paper's stopping rule acts on what the camera saw a latency ago: with the sqrt
      // profile the arm arrives at ~0.6 m/s^2 x (total lag) and stops a little past the goal.
      EXPECT_LT(r.final_error, latency <= 0.02 ? 0.002 : 0.004);  // m
      EXPECT_TRUE(r.at_rest);
      EXPECT_EQ(r.final_width, ControllerConfig{}.object_width);
      // The synergy: the gripper was already closing before the arm arrived.
      if (start.norm() > 0.1) {
        EXPECT_LT(r.width_at_converge, 0.08);  // FakePolicy's setup
      }
      EXPECT_EQ(r.violations, 0u);
      std::printf(
          "[ closed loop ] start (%.2f, %.2f, %.2f) latency %2.0f ms: converged at %.2f s, "
          "final error %.2f mm\n",
          start.x(), start.y(), start.z(), latency * 1e3, r.converge_time, r.final_error * 1e3);
    }
  }
}

}  // namespace
}  // namespace seegrasp::control
