// `seegrasp bench` section "control": the integrator's costs (issue 6): Controller::tick with the
// paper network on one core (the other is the robot's; p99 must fit one 25 Hz period, 40 ms), and
// the 1 kHz CommandFilter (<= 5 us).
#include <chrono>
#include <cmath>

#include "bench.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::cli {
namespace {

using Clock = std::chrono::steady_clock;

// Detections that move a little every tick, as in an approach.
control::Observation frame(int i) {
  return control::Observation::from_circle(
      {320 + 40 * std::sin(0.05 * i), 240 + 30 * std::cos(0.07 * i)}, 60 + 10 * std::sin(0.03 * i),
      {640, 480});
}

nlohmann::json time_controller(const char* preset, bool bf16_head, int ticks) {
  nn::Model model = nn::Model::random(nn::Architecture::preset(preset), 1);
  nn::LabelNormalization labels;
  labels.action_min = {-0.5, -0.5, -0.5, 0.0};
  labels.action_max = {0.5, 0.5, 0.5, 1.0};
  model.label_normalization = labels;
  model.setup = nn::ModelSetup{};  // random weights, but a setup so that nothing is assumed
  control::ControllerConfig config;
  config.inference_threads = 1;
  config.head_precision = bf16_head ? nn::HeadPrecision::Bf16 : nn::HeadPrecision::F32;
  config.stop_speed = 0.0;  // random weights: never latch Converged, keep running the network
  control::Controller controller = control::Controller::from_model(std::move(model), config);
  for (int i = 0; i < 3; ++i) controller.tick(frame(i), 0.04);
  std::vector<double> wall_ms, cpu_ms;
  for (int i = 0; i < ticks; ++i) {
    const auto start = Clock::now();
    const double cpu0 = thread_cpu_s();
    const control::Command c = controller.tick(frame(i), 0.04);
    cpu_ms.push_back((thread_cpu_s() - cpu0) * 1e3);
    wall_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    if (!c.linear_velocity.allFinite()) throw seegrasp::Error("bench: the controller returned NaN");
  }
  nlohmann::json out;
  out["tick_ms_median"] = percentile(wall_ms, 0.5);
  out["tick_ms_p99"] = percentile(wall_ms, 0.99);
  out["tick_cpu_ms_median"] = percentile(cpu_ms, 0.5);
  out["tick_cpu_ms_p99"] = percentile(cpu_ms, 0.99);
  out["ticks"] = ticks;
  return out;
}

nlohmann::json time_filter(int steps) {
  control::CommandFilter filter(control::ControllerConfig{.max_width = 0.08});
  control::Command command{};
  command.status = control::Status::Approaching;
  command.reason = "bench";
  command.gripper_width = 0.05;
  const Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double sink = 0;
  const auto start = Clock::now();
  for (int i = 0; i < steps; ++i) {
    if (i % 40 == 0) {  // a new 25 Hz command every 40 steps
      command.sequence += 1;
      command.linear_velocity = Eigen::Vector3d(0.1 * std::sin(0.01 * i), 0.05, -0.02);
    }
    sink += filter.update(command, rotation, 0.001).linear_velocity.x();
  }
  const double us =
      std::chrono::duration<double, std::micro>(Clock::now() - start).count() / steps;
  nlohmann::json out;
  out["update_us_mean"] = us;
  out["steps"] = steps;
  out["checksum"] = sink;  // keeps the loop from being optimised away
  return out;
}

nlohmann::json bench_control(const BenchOptions& options) {
  nlohmann::json out;
  out["threads"] = 1;
  out["paper"] = time_controller("paper", false, options.quick ? 20 : 200);
  out["paper_bf16_head"] = time_controller("paper", true, options.quick ? 20 : 200);
  out["quick"] = time_controller("quick", false, options.quick ? 100 : 1000);
  out["filter_1khz"] = time_filter(options.quick ? 100000 : 1000000);
  out["load_average_1min"] = load_average();
  return out;
}

}  // namespace

SEEGRASP_BENCH_SECTION("control", bench_control)

}  // namespace seegrasp::cli
