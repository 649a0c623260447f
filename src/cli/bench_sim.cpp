// `seegrasp bench` section "sim": the simulator's cost per 25 Hz control tick on one core, what
// the expert and the evaluation pay per step (issue 3's budget: <= 0.5 ms).
#include <chrono>
#include <cmath>

#include "bench.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/world.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::cli {
namespace {

nlohmann::json bench_sim(const BenchOptions& options) {
  const sim::RobotDescription robot = sim::panda::load();
  const sim::World probe(robot);
  sim::SceneConfig scene;
  scene.object = sim::ObjectShape::sphere(0.03);
  // The ball 0.25 m ahead of the camera at the start pose: a disc of ~20 px radius at 224.
  scene.path =
      sim::ObjectPath::fixed(probe.base_T_camera() * Eigen::Vector3d(0.02, -0.01, 0.25));
  sim::World world(robot, {}, scene);
  const vision::IconicConfig iconic_config{.size = 224, .channels = 3};
  cv::Mat mask, iconic;
  const int ticks = options.quick ? 200 : 2000;
  std::vector<double> wall_us, cpu_us;
  wall_us.reserve(ticks);
  cpu_us.reserve(ticks);
  for (int k = -20; k < ticks; ++k) {
    // A velocity that circles keeps the arm near its start however long the run.
    const double a = 0.1 * k;
    const Eigen::Vector3d v(0.08 * std::cos(a), 0.08 * std::sin(a), 0.02 * std::sin(0.3 * a));
    const auto start = std::chrono::steady_clock::now();
    const double cpu0 = thread_cpu_s();
    world.step(v);
    world.render_object_mask(mask);
    (void)vision::render_iconic_from_mask(mask, iconic_config, iconic);
    const double cpu = thread_cpu_s() - cpu0;
    const double wall =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    if (k >= 0) {  // the first ticks size the buffers
      wall_us.push_back(wall);
      cpu_us.push_back(cpu * 1e6);
    }
  }
  nlohmann::json out;
  out["what"] = "10 physics substeps (FK + DLS controller + Bullet) + mask + iconic 224 RGB";
  out["ticks"] = ticks;
  out["tick_us_median"] = percentile(wall_us, 0.5);
  out["tick_us_p99"] = percentile(wall_us, 0.99);
  out["tick_cpu_us_median"] = percentile(cpu_us, 0.5);
  out["load_average_1min"] = load_average();
  return out;
}

}  // namespace

SEEGRASP_BENCH_SECTION("sim", bench_sim)

}  // namespace seegrasp::cli
