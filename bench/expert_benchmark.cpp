// Cost of the demonstration generator, per control tick (= per recorded sample).
//   BM_GeneratorTick/<size>/<channels>: whole demonstrations on one thread (start sampling, IK,
//     physics, rendering, labels, states), reported per sample: `items_per_second` is samples/s
//     of one core. The writer's compression is not included (seegrasp generate measures that).
//   BM_RenderDetection/<size>/<noise>: the image part of a tick alone (mask, noise, iconic image).
//   BM_ExpertCommand: the label (the expert field).
// Run: build/expert_benchmark [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/expert/demo_generator.hpp"
#include "seegrasp/expert/expert_field.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/robot_description.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/vision/detection_noise.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace {

using namespace seegrasp;
using namespace seegrasp::expert;

const sim::RobotDescription& robot() {
  static const sim::RobotDescription r = sim::panda::load();
  return r;
}

void BM_GeneratorTick(benchmark::State& state) {
  GeneratorConfig c;
  c.image = {.size = static_cast<int>(state.range(0)), .channels = static_cast<int>(state.range(1))};
  c.world.camera.resolution = c.image.size;
  DemoGenerator generator(c, robot());
  std::uint64_t index = 0, samples = 0;
  for (auto _ : state) {
    const DemoResult r = generator.generate(1, index++);
    samples += r.demo.num_samples;
    benchmark::DoNotOptimize(r.demo.actions.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  // Samples per second, inverted: the wall time of one tick.
  state.counters["time_per_tick"] = benchmark::Counter(
      static_cast<double>(samples), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["samples_per_demo"] =
      static_cast<double>(samples) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_GeneratorTick)->Args({96, 1})->Args({224, 3})->Unit(benchmark::kMillisecond);

void BM_RenderDetection(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const sim::PinholeCamera camera({.fov_deg = 70.0, .resolution = size});
  const vision::IconicConfig image{.size = size, .channels = 3};
  vision::DetectionNoise noise(state.range(1) != 0
                                   ? vision::DetectionNoiseConfig::training_default()
                                   : vision::DetectionNoiseConfig::none());
  Rng rng(1);
  cv::Mat mask, out;
  int i = 0;
  for (auto _ : state) {
    const Eigen::Vector3d ball(0.01 * (i % 5), -0.005 * (i % 3), 0.2 + 0.001 * (i % 7));
    sim::render_sphere_mask(camera, ball, 0.03, mask);
    const auto seen = noise.apply(vision::circle_from_mask(mask), mask.size(), rng);
    benchmark::DoNotOptimize(
        vision::render_iconic_from_detection(seen, mask.size(), image, out).iconic.radius);
    ++i;
  }
}
BENCHMARK(BM_RenderDetection)->Args({96, 0})->Args({224, 0})->Args({224, 1})
    ->Unit(benchmark::kMicrosecond);

void BM_ExpertCommand(benchmark::State& state) {
  const ExpertFieldConfig config;
  Eigen::Vector3d p(0.05, -0.02, 0.2);
  for (auto _ : state) {
    const ExpertCommand c = expert_command(config, p, 0.03);
    benchmark::DoNotOptimize(c.velocity.data());
    p.z() = 0.2 + 1e-9 * c.width_fraction;
  }
}
BENCHMARK(BM_ExpertCommand);

}  // namespace

BENCHMARK_MAIN();
