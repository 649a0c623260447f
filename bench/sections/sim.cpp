// The "sim" section: the simulator's cost per 25 Hz control tick on one core, what the expert and
// the evaluation pay per step (target: <= 0.5 ms).
#include <chrono>

#include "../measure.hpp"
#include "../sections.hpp"
#include "../sim_workloads.hpp"

namespace seegrasp::bench {

nlohmann::json sim_section(const Options& options) {
  SimTick workload(/*iconic_channels=*/3, /*ball_radius=*/0.03);
  const int ticks = options.quick ? 200 : 2000;
  std::vector<double> wall_us, cpu_us;
  wall_us.reserve(ticks);
  cpu_us.reserve(ticks);
  for (int k = -20; k < ticks; ++k) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu0 = thread_cpu_s();
    (void)workload.tick();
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

}  // namespace seegrasp::bench
