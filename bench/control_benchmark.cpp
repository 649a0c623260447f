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

#include "control_workloads.hpp"
#include "measure.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/control/motion_limiter.hpp"
#include "seegrasp/nn/model.hpp"

namespace {

using namespace seegrasp;
using namespace seegrasp::control;

using bench::bench_labels;
using bench::moving_detection;

void report_percentiles(benchmark::State& state, const std::vector<double>& ms,
                        const char* prefix) {
  if (ms.empty()) return;
  const std::string p(prefix);
  state.counters[p + "median_ms"] = bench::percentile(ms, 0.5);
  state.counters[p + "p99_ms"] = bench::percentile(ms, 0.99);
  state.counters[p + "max_ms"] = bench::percentile(ms, 1.0);
}

void BM_ControllerTick(benchmark::State& state, const char* preset, bool bf16_head) {
  bench::ControllerTick workload(preset, bf16_head);
  std::vector<double> ms, cpu;
  ms.reserve(10000);
  cpu.reserve(10000);
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = bench::thread_cpu_s();
    const Command c = workload.tick();
    cpu.push_back((bench::thread_cpu_s() - cpu_start) * 1e3);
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
  nn::LabelNormalization label_normalization() const override { return bench_labels(); }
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
  for (auto _ : state) benchmark::DoNotOptimize(controller.tick(moving_detection(i++), 0.04));
}
BENCHMARK(BM_ControllerTickOverhead)->Unit(benchmark::kMicrosecond);

void BM_CommandFilterUpdate(benchmark::State& state) {
  bench::FilterSteps workload;
  for (auto _ : state) benchmark::DoNotOptimize(workload.step());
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
