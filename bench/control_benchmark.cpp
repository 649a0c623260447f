// Latency of the controller's two stages.
//   BM_ControllerTick/<preset>: one 25 Hz tick with a random-weight network of that preset, on
//     one thread (inference_threads = 1; the robot's loop has the other core). Each tick is
//     timed on its own; the counters give the median, p99 and max in ms of the wall clock and
//     (cpu_*) of the thread's CPU time (target: p99 <= 40 ms for the paper preset, inside one
//     25 Hz period). paper_bf16_head keeps the head's weights in bf16 (ControllerConfig).
//   BM_ControllerTickOverhead: the same tick around a policy that does nothing, 224 px input:
//     what the controller itself adds (disc rendering, limiter, width).
//   BM_CommandFilterUpdate: one 1 kHz step (target <= 5 us).
//   BM_MotionLimiterStep: the limiter alone.
// Run: build/control_benchmark [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/control/motion_limiter.hpp"
#include "seegrasp/nn/model.hpp"

namespace {

using namespace seegrasp;
using namespace seegrasp::control;

nn::LabelNormalization labels() {
  nn::LabelNormalization n;
  n.action_min = {-0.5, -0.5, -0.5, 0.0};
  n.action_max = {0.5, 0.5, 0.5, 1.0};
  return n;
}

// Detections that move a little every tick, as a real approach does.
Observation frame(int i) {
  return Observation::from_circle({320 + 40 * std::sin(0.05 * i), 240 + 30 * std::cos(0.07 * i)},
                                  60 + 10 * std::sin(0.03 * i), {640, 480});
}

// This thread's CPU time, ms: on a shared machine it says what a dedicated core would take
// better than the wall clock does (which also counts the time other processes ran).
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

void report_percentiles(benchmark::State& state, std::vector<double>& ms, const char* prefix) {
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  const auto at = [&](double q) {
    return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * (ms.size() - 1) + 0.5))];
  };
  const std::string p(prefix);
  state.counters[p + "median_ms"] = at(0.5);
  state.counters[p + "p99_ms"] = at(0.99);
  state.counters[p + "max_ms"] = ms.back();
}

void BM_ControllerTick(benchmark::State& state, const char* preset, bool bf16_head) {
  nn::Model model = nn::Model::random(nn::Architecture::preset(preset), 1);
  model.label_normalization = labels();
  model.setup = nn::ModelSetup{};  // random weights, but a setup so that nothing is assumed
  ControllerConfig config;
  config.inference_threads = 1;
  config.head_precision = bf16_head ? nn::HeadPrecision::Bf16 : nn::HeadPrecision::F32;
  config.stop_speed = 0.0;  // keep running the network: never latch Converged
  Controller controller = Controller::from_model(std::move(model), config, preset);
  for (int i = 0; i < 3; ++i) controller.tick(frame(i), 0.04);  // warm-up
  std::vector<double> ms, cpu;
  ms.reserve(10000);
  cpu.reserve(10000);
  int i = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = thread_cpu_ms();
    const Command c = controller.tick(frame(i++), 0.04);
    cpu.push_back(thread_cpu_ms() - cpu_start);
    const auto stop = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(c);
    ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
  }
  report_percentiles(state, ms, "");
  report_percentiles(state, cpu, "cpu_");
}
BENCHMARK_CAPTURE(BM_ControllerTick, paper, "paper", false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(200);
BENCHMARK_CAPTURE(BM_ControllerTick, paper_bf16_head, "paper", true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(200);
BENCHMARK_CAPTURE(BM_ControllerTick, quick, "quick", false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(500);

class NullPolicy : public Policy {
 public:
  vision::IconicConfig input() const override { return vision::IconicConfig{.size = 224}; }
  nn::LabelNormalization label_normalization() const override { return labels(); }
  void set_target(const cv::Mat&) override {}
  std::array<float, 4> predict(const cv::Mat& image) override {
    return {0.6f, 0.5f, 0.5f, image.data[0] / 255.0f};
  }
  std::string describe() const override { return "null"; }
};

void BM_ControllerTickOverhead(benchmark::State& state) {
  Controller controller(std::make_unique<NullPolicy>(),
                        ControllerConfig{.stop_speed = 0.0, .max_width = 0.08});
  int i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(controller.tick(frame(i++), 0.04));
}
BENCHMARK(BM_ControllerTickOverhead)->Unit(benchmark::kMicrosecond);

void BM_CommandFilterUpdate(benchmark::State& state) {
  CommandFilter filter(ControllerConfig{.max_width = 0.08});
  Command command;
  command.status = Status::Approaching;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  int i = 0;
  for (auto _ : state) {
    if (i % 40 == 0) {  // a new 25 Hz command every 40 steps, with large changes
      ++command.sequence;
      command.linear_velocity = Eigen::Vector3d(0.3 * std::sin(0.01 * i), 0.2 * std::cos(0.013 * i),
                                                (i / 40) % 2 ? 0.2 : -0.2);
    }
    ++i;
    benchmark::DoNotOptimize(filter.update(command, rotation, 1e-3));
  }
}
BENCHMARK(BM_CommandFilterUpdate)->Unit(benchmark::kNanosecond);

void BM_MotionLimiterStep(benchmark::State& state) {
  MotionLimiter limiter;
  int i = 0;
  for (auto _ : state) {
    const double s = (i++ / 200) % 2 ? 0.25 : -0.25;
    benchmark::DoNotOptimize(limiter.step(Eigen::Vector3d(s, 0.5 * s, 0.1), 1e-3));
  }
}
BENCHMARK(BM_MotionLimiterStep)->Unit(benchmark::kNanosecond);

}  // namespace

BENCHMARK_MAIN();
