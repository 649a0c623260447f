// The "control" section: the integrator's costs: Controller::tick with the paper network on one
// core (the other is the robot's; p99 must fit one 25 Hz period, 40 ms), and the 1 kHz
// CommandFilter (<= 5 us).
#include <chrono>

#include "../control_workloads.hpp"
#include "../measure.hpp"
#include "../sections.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::bench {

namespace {

using Clock = std::chrono::steady_clock;

nlohmann::json time_controller(const char* preset, bool bf16_head, int ticks) {
  ControllerTick workload(preset, bf16_head);
  std::vector<double> wall_ms, cpu_ms;
  for (int i = 0; i < ticks; ++i) {
    const auto start = Clock::now();
    const double cpu0 = thread_cpu_s();
    const control::Command c = workload.tick();
    cpu_ms.push_back((thread_cpu_s() - cpu0) * 1e3);
    wall_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    if (!c.camera_linear_velocity.allFinite()) throw seegrasp::Error("bench: the controller returned NaN");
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
  FilterSteps workload;
  double sink = 0;
  const auto start = Clock::now();
  for (int i = 0; i < steps; ++i) sink += workload.step().base_linear_velocity.x();
  const double us = std::chrono::duration<double, std::micro>(Clock::now() - start).count() / steps;
  nlohmann::json out;
  out["update_us_mean"] = us;
  out["steps"] = steps;
  out["checksum"] = sink;  // keeps the loop from being optimised away
  return out;
}

}  // namespace

nlohmann::json control_section(const Options& options) {
  nlohmann::json out;
  out["threads"] = 1;
  out["paper"] = time_controller("paper", false, options.quick ? 20 : 200);
  out["paper_bf16_head"] = time_controller("paper", true, options.quick ? 20 : 200);
  out["quick"] = time_controller("quick", false, options.quick ? 100 : 1000);
  out["filter_1khz"] = time_filter(options.quick ? 100000 : 1000000);
  out["load_average_1min"] = load_average();
  return out;
}

}  // namespace seegrasp::bench
