// The presets section's training figures: a training step as the trainer runs it (zero the
// gradients, forward + backward on a batch of pairs sharing one target, one Adam update) in
// float32 and, where the CPU has AVX-512 BF16, in bf16 mixed precision; steps taken while another
// process held a core are repeated (measure.hpp). With --profile each stage's GFLOP/s against the
// machine's measured multiply-add peak.
#include "training.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <iostream>

#include "../measure.hpp"
#include "random_images.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/optimizer.hpp"
#include "seegrasp/nn/training_precision.hpp"
#include "seegrasp/nn/training_session.hpp"

namespace seegrasp::bench {
namespace {


// A thread whose wall time in a computing stage exceeds its CPU time by more than 10% (and
// 0.05 ms) was held off its core; waits at barriers are expected to exceed it.
bool stage_contended(const nn::StageTime& s) {
  if (s.stage.find("wait") != std::string::npos) return false;
  for (std::size_t t = 0; t < s.thread_wall_ms.size(); ++t) {
    const double wall = s.thread_wall_ms[t], cpu = s.thread_cpu_ms[t];
    if (wall - cpu > std::max(0.05, 0.1 * wall)) return true;
  }
  return false;
}

// Team GFLOP/s of a stage from its CPU time (mean over the threads): what the kernels give
// while they run, whatever else the machine does.
double stage_gflops(const nn::StageTime& s) {
  return s.flops > 0 && s.cpu_ms > 0 ? s.flops / (s.cpu_ms * 1e6) : 0.0;
}

nlohmann::json one_precision(const nn::Model& model, int threads, int batch, int steps,
                             nn::TrainingPrecision precision, const Options& options,
                             const nn::PeakFlops& peak) {
  const nn::Architecture& a = model.architecture;
  nn::Model trained = model;
  const RandomImages current(batch, a, 3), target(1, a, 2);
  const std::vector<std::array<float, 4>> labels(batch, {0.5f, 0.5f, 0.5f, 0.5f});
  nn::TrainingSession session(
      a, {}, {.threads = threads, .precision = precision, .profile = options.profile});
  nn::Gradients gradients(a);
  nn::Adam adam(trained.weights);
  std::uint64_t step = 0;
  const auto run = [&] {
    gradients.set_zero();
    session.forward_backward(trained.weights, {current.views, target.views, labels, {}}, gradients,
                             step++);
    adam.step(trained.weights, gradients, threads);
  };
  run();  // sizes the workspace
  session.reset_profile();
  const Samples s = repeat_until_clean(run, steps, 4 * steps);
  const double step_ms = percentile(s.figure_ms(), 0.5);
  nlohmann::json out = {{"batch", batch},
                        {"step_ms_median", step_ms},
                        {"pairs_per_s", batch / (step_ms / 1000.0)},
                        {"cpu_ms_per_pair", percentile(s.cpu_ms, 0.5) / batch},
                        {"contention", s.describe()}};
  const std::string name(nn::training_precision_name(precision));
  std::cerr << "  training " << name << ", batch " << batch << ": " << step_ms << " ms per step = "
            << out["pairs_per_s"] << " pairs/s (" << s.clean_ms.size() << " of "
            << s.all_ms.size() << " steps uncontended" << (s.contended() ? ": CONTENDED" : "")
            << ")\n";
  if (options.profile) {
    const double peak_gflops =
        precision == nn::TrainingPrecision::Bf16 ? peak.bf16_gflops : peak.fp32_gflops;
    const nn::SessionProfile p = session.profile();
    out["profile"] = stages_json(p, peak_gflops);
    std::cerr << "  training step profile (" << name << ", " << threads
              << " threads, ms per step, the optimiser excluded; GFLOP/s from CPU time against "
              << peak_gflops << " measured peak):\n";
    print_stages(p, "forward_backward", peak_gflops);
  }
  return out;
}

}  // namespace

nlohmann::json stages_json(const nn::SessionProfile& p, double peak_gflops) {
  nlohmann::json out;
  out["calls"] = p.calls;
  out["threads"] = p.threads;
  out["call_wall_ms"] = p.wall_ms;
  out["peak_gflops"] = peak_gflops;
  for (const auto& s : p.stages) {
    if (s.wall_max_ms == 0 && s.cpu_ms == 0) continue;  // a stage this network does not have
    nlohmann::json row = {{"stage", s.stage},
                          {"wall_ms", s.wall_ms},
                          {"wall_max_ms", s.wall_max_ms},
                          {"cpu_ms", s.cpu_ms},
                          {"thread_wall_ms", s.thread_wall_ms},
                          {"thread_cpu_ms", s.thread_cpu_ms},
                          {"contended", stage_contended(s)}};
    if (s.flops > 0) {
      row["flops"] = s.flops;
      row["gflops"] = stage_gflops(s);
      if (peak_gflops > 0) row["share_of_peak"] = stage_gflops(s) / peak_gflops;
    }
    out["stages"].push_back(row);
  }
  return out;
}

void print_stages(const nn::SessionProfile& p, const char* whole, double peak_gflops) {
  for (const auto& s : p.stages) {
    if (s.wall_max_ms == 0 && s.cpu_ms == 0) continue;
    std::fprintf(stderr, "    %-28s wall %8.3f  max %8.3f  cpu %8.3f", s.stage.c_str(), s.wall_ms,
                 s.wall_max_ms, s.cpu_ms);
    if (s.flops > 0) {
      std::fprintf(stderr, "  %7.1f GFLOP/s", stage_gflops(s));
      if (peak_gflops > 0) std::fprintf(stderr, " %5.1f%%", 100 * stage_gflops(s) / peak_gflops);
    }
    std::fprintf(stderr, "%s\n", stage_contended(s) ? "  (held off a core)" : "");
  }
  std::fprintf(stderr, "    %-28s wall %8.3f\n", whole, p.wall_ms);
}

nlohmann::json training_figures(const nn::Model& model, int threads, int batch, int steps,
                                const Options& options, const nn::PeakFlops& peak) {
  nlohmann::json out;
  for (const nn::TrainingPrecision precision :
       {nn::TrainingPrecision::F32, nn::TrainingPrecision::Bf16}) {
    if (!nn::training_precision_supported(precision)) continue;
    out[std::string(nn::training_precision_name(precision))] =
        one_precision(model, threads, batch, steps, precision, options, peak);
  }
  return out;
}

}  // namespace seegrasp::bench
