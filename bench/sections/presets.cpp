// The "presets" section: the speed figures of each network preset with random weights (tick
// latency in float32 and with bfloat16 and int8 heads, on the given threads and on one, pair
// forward, training throughput in each precision (training.cpp), peak memory, the kernels chosen
// and the measured multiply-add peak; with --profile every stage). Every figure is repeated
// until enough samples ran without another process holding a core, and says how many did
// (measure.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "../measure.hpp"
#include "random_images.hpp"
#include "../sections.hpp"
#include "seegrasp/core/resource_usage.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/kernels.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/threads.hpp"
#include "training.hpp"

namespace seegrasp::bench {
namespace {

const std::vector<std::string> kPresets = {"quick", "paper_128", "paper"};

nn::Architecture preset_architecture(const std::string& name) {
  if (name == "paper_128") {
    nn::Architecture a = nn::Architecture::paper();
    a.input_size = 128;
    return a;
  }
  return nn::Architecture::preset(name);
}


// `ticks` uncontended ticks (at most 5 x ticks in all) after 5 warm-up ones, into out[key_*]:
// median, p99, CPU time per tick (all threads) and how many were contended.
void time_ticks(nn::InferenceSession& session, const RandomImages& images, int ticks,
                nlohmann::json& out, const std::string& key) {
  for (int i = 0; i < 5; ++i) (void)session.predict(images.views[i % images.views.size()]);
  std::size_t i = 0;
  const Samples s = repeat_until_clean(
      [&] { (void)session.predict(images.views[i++ % images.views.size()]); }, ticks, 5 * ticks);
  out[key + "_ms_median"] = percentile(s.figure_ms(), 0.5);
  out[key + "_ms_p99"] = percentile(s.figure_ms(), 0.99);
  out[key + "_cpu_ms"] = percentile(s.cpu_ms, 0.5);
  out[key + "_contention"] = s.describe();
  std::cerr << "  " << key << ": " << out[key + "_ms_median"] << " ms (p99 "
            << out[key + "_ms_p99"] << "; " << s.clean_ms.size() << " of " << s.all_ms.size()
            << " uncontended" << (s.contended() ? ": CONTENDED" : "") << ")\n";
}

// Every stage of a tick (float32 head), per thread, and a table of it on stderr.
nlohmann::json profile_ticks(const nn::Model& model, const RandomImages& images, int threads,
                             int ticks) {
  nn::InferenceSession session(model, {.threads = threads, .profile = true});
  session.set_target(images.views[0]);
  for (int i = 0; i < 5; ++i) (void)session.predict(images.views[1 + i % 7]);
  session.reset_profile();
  for (int i = 0; i < ticks; ++i) (void)session.predict(images.views[1 + i % 7]);
  const nn::SessionProfile p = session.profile();
  std::cerr << "  tick profile (" << threads << " threads, ms per tick; wall: mean over threads, "
            << "max: slowest thread):\n";
  print_stages(p, "whole tick", 0);
  return stages_json(p, 0);
}

// The tick in float32 and with the narrower heads, on `threads` and on one, and the pair forward.
void time_inference(const nn::Model& model, const RandomImages& images, int threads, int ticks,
                    int pairs, nlohmann::json& out) {
  {
    nn::InferenceSession session(model, {.threads = threads});
    out["kernels"] = std::string(nn::kernel_isa_name(session.kernel_isa()));
    for (int l = 0; l < nn::kConvLayers; ++l) {
      out["convolutions"].push_back(session.convolution_method(l));
    }
    session.set_target(images.views[0]);
    time_ticks(session, images, ticks, out, "tick");
    int i = 0;
    const Samples s = repeat_until_clean(
        [&] { (void)session.predict_pair(images.views[(++i) % 8], images.views[0]); }, pairs,
        4 * pairs);
    out["pair_ms_median"] = percentile(s.figure_ms(), 0.5);
    out["pair_contention"] = s.describe();
  }
  for (const nn::HeadPrecision precision : {nn::HeadPrecision::Bf16, nn::HeadPrecision::Int8}) {
    // The same ticks with the head stored narrower, and what that costs in accuracy: the largest
    // output difference from the float32 pair forward over the sample images (random weights:
    // docs/network.md has the same figure for a trained model).
    const std::string name(nn::head_precision_name(precision));
    nn::InferenceSession session(model, {.threads = threads, .head_precision = precision});
    session.set_target(images.views[0]);
    time_ticks(session, images, ticks, out, "tick_" + name);
    double worst = 0;
    for (int i = 1; i < 8; ++i) {
      const auto narrow = session.predict(images.views[i]);
      const auto exact = session.predict_pair(images.views[i], images.views[0]);
      for (int k = 0; k < 4; ++k) worst = std::max(worst, double(std::abs(narrow[k] - exact[k])));
    }
    out[name + "_max_abs_output_error"] = worst;
  }
  if (threads > 1) {
    // One core, as a robot PC beside its real-time loop has: float32 and the int8 head.
    for (const nn::HeadPrecision precision : {nn::HeadPrecision::F32, nn::HeadPrecision::Int8}) {
      const std::string name(nn::head_precision_name(precision));
      nn::InferenceSession session(model, {.threads = 1, .head_precision = precision});
      session.set_target(images.views[0]);
      time_ticks(session, images, ticks, out, "tick_1thread_" + name);
    }
  }
}

nlohmann::json bench_preset(const std::string& name, const Options& options) {
  const nn::Architecture a = preset_architecture(name);
  const int threads = options.threads > 0 ? options.threads : nn::default_threads();
  const int ticks = options.quick ? 50 : 200;
  const int pairs = options.quick ? 10 : 30;
  const int train_steps = options.quick ? 1 : 3;
  std::cerr << "bench " << name << ": " << a.input_size << "x" << a.input_size << " "
            << nn::pixel_format_name(a.pixel_format) << ", width x" << a.width_multiplier << ", "
            << a.parameter_count() << " parameters, " << threads << " threads\n";
  const nn::Model model = nn::Model::random(a, 1);
  RandomImages images(8, a, 2);
  nlohmann::json out;
  const nn::PeakFlops peak = nn::measure_peak_flops(threads);
  out["peak"] = {{"threads", peak.threads},
                 {"fp32_gflops", peak.fp32_gflops},
                 {"fp32_wall_gflops", peak.fp32_wall_gflops},
                 {"bf16_gflops", peak.bf16_gflops},
                 {"bf16_wall_gflops", peak.bf16_wall_gflops},
                 {"contended", peak.contended}};
  std::cerr << "  measured peak (" << threads << " threads, CPU time): " << peak.fp32_gflops
            << " GFLOP/s fp32, " << peak.bf16_gflops << " bf16" << (peak.contended ? " (wall "
            + std::to_string(peak.fp32_wall_gflops) + ": contended)" : "") << "\n";
  if (!options.training_only) {
    time_inference(model, images, threads, ticks, pairs, out);
    if (options.profile) out["profile"]["tick"] = profile_ticks(model, images, threads, ticks);
  }
  // The trainer's step at the paper's batch, and for the quick preset also at its recipe's
  // batch (64: `seegrasp demo`'s training).
  out["train"] = training_figures(model, threads, 256, train_steps, options, peak);
  if (name == "quick") {
    Options plain = options;
    plain.profile = false;
    out["train_batch64"] = training_figures(model, threads, 64, 4 * train_steps, plain, peak);
  }
  out["input_size"] = a.input_size;
  out["pixel_format"] = std::string(nn::pixel_format_name(a.pixel_format));
  out["width_multiplier"] = a.width_multiplier;
  out["parameters"] = a.parameter_count();
  out["ticks"] = ticks;
  out["load_average_1min_at_end"] = load_average();
  out["peak_rss_mb"] = peak_rss_mib();
  return out;
}

}  // namespace

nlohmann::json presets_section(const Options& options) {
  nlohmann::json presets = nlohmann::json::object();
  if (options.preset == "all") {
    for (const auto& name : kPresets) {
      presets[name] =
          options.preset_in_child ? options.preset_in_child(name) : bench_preset(name, options);
    }
  } else {
    presets[options.preset] = bench_preset(options.preset, options);
  }
  return presets;
}

}  // namespace seegrasp::bench
