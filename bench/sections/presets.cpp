// The "presets" section: the speed figures of each network preset with random weights (tick
// latency in float32 and with bfloat16 and int8 heads, on the given threads and on one, pair
// forward, training throughput, peak memory, the kernels chosen; with --profile every stage).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "../measure.hpp"
#include "../sections.hpp"
#include "seegrasp/core/resource_usage.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/kernels.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/optimizer.hpp"
#include "seegrasp/nn/threads.hpp"
#include "seegrasp/nn/training_session.hpp"

namespace seegrasp::bench {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

const std::vector<std::string> kPresets = {"quick", "paper_128", "paper"};

nn::Architecture preset_architecture(const std::string& name) {
  if (name == "paper_128") {
    nn::Architecture a = nn::Architecture::paper();
    a.input_size = 128;
    return a;
  }
  return nn::Architecture::preset(name);
}

struct Images {
  std::vector<std::vector<std::uint8_t>> data;
  std::vector<nn::ImageView> views;
  Images(int count, const nn::Architecture& a, std::uint64_t seed) {
    const int side = a.input_size, channels = a.input_channels();
    for (int i = 0; i < count; ++i) {
      Rng rng = Rng::for_item(seed, i);
      std::vector<std::uint8_t> image(std::size_t(side) * side * channels);
      for (auto& v : image) v = static_cast<std::uint8_t>(rng.below(256));
      data.push_back(std::move(image));
    }
    for (auto& d : data) views.push_back({d.data(), side, side, channels});
  }
};

struct TickTimes {
  double median_ms, p99_ms, cpu_ms;  // cpu_ms: process CPU time per tick (all threads)
};

TickTimes time_ticks(nn::InferenceSession& session, const Images& images, int ticks) {
  for (int i = 0; i < 5; ++i) (void)session.predict(images.views[i % images.views.size()]);
  std::vector<double> ms;
  const double cpu0 = process_cpu_s();
  for (int i = 0; i < ticks; ++i) {
    const auto start = Clock::now();
    (void)session.predict(images.views[i % images.views.size()]);
    ms.push_back(ms_since(start));
  }
  return {percentile(ms, 0.5), percentile(ms, 0.99), (process_cpu_s() - cpu0) * 1e3 / ticks};
}

nlohmann::json stages_json(const nn::SessionProfile& p) {
  nlohmann::json out;
  out["calls"] = p.calls;
  out["threads"] = p.threads;
  out["call_wall_ms"] = p.wall_ms;
  for (const auto& s : p.stages) {
    if (s.wall_max_ms == 0 && s.cpu_ms == 0) continue;  // a stage this network does not have
    out["stages"].push_back({{"stage", s.stage},
                             {"wall_ms", s.wall_ms},
                             {"wall_max_ms", s.wall_max_ms},
                             {"cpu_ms", s.cpu_ms}});
  }
  return out;
}

// A profile as a table on stderr, one row per stage this network has, then the whole call.
void print_stages(const nn::SessionProfile& p, const char* whole) {
  for (const auto& s : p.stages) {
    if (s.wall_max_ms == 0 && s.cpu_ms == 0) continue;
    std::fprintf(stderr, "    %-26s wall %8.3f  max %8.3f  cpu %8.3f\n", s.stage.c_str(),
                 s.wall_ms, s.wall_max_ms, s.cpu_ms);
  }
  std::fprintf(stderr, "    %-26s wall %8.3f\n", whole, p.wall_ms);
}

// Every stage of a tick (float32 head), per thread, and a table of it on stderr.
nlohmann::json profile_preset(const nn::Model& model, const Images& images, int threads,
                              int ticks) {
  nn::InferenceSession session(model, {.threads = threads, .profile = true});
  session.set_target(images.views[0]);
  for (int i = 0; i < 5; ++i) (void)session.predict(images.views[1 + i % 7]);
  session.reset_profile();
  for (int i = 0; i < ticks; ++i) (void)session.predict(images.views[1 + i % 7]);
  const nn::SessionProfile p = session.profile();
  std::cerr << "  tick profile (" << threads << " threads, ms per tick; wall: mean over threads, "
            << "max: slowest thread):\n";
  print_stages(p, "whole tick");
  return {{"tick", stages_json(p)}};
}

nlohmann::json bench_preset(const std::string& name, const Options& options) {
  const nn::Architecture a = preset_architecture(name);
  const int threads = options.threads > 0 ? options.threads : nn::default_threads();
  const int ticks = options.quick ? 50 : 200;
  const int pairs = options.quick ? 10 : 30;
  const int train_steps = options.quick ? 1 : 3;
  const int batch = 256;
  std::cerr << "bench " << name << ": " << a.input_size << "x" << a.input_size << " "
            << nn::pixel_format_name(a.pixel_format) << ", width x" << a.width_multiplier << ", "
            << a.parameter_count() << " parameters, " << threads << " threads\n";
  const nn::Model model = nn::Model::random(a, 1);
  Images images(8, a, 2);
  nlohmann::json out;

  {
    nn::InferenceSession session(model, {.threads = threads});
    out["kernels"] = std::string(nn::kernel_isa_name(session.kernel_isa()));
    for (int l = 0; l < nn::kConvLayers; ++l) {
      out["convolutions"].push_back(session.convolution_method(l));
    }
    session.set_target(images.views[0]);
    const auto [median, p99, cpu] = time_ticks(session, images, ticks);
    out["tick_ms_median"] = median;
    out["tick_ms_p99"] = p99;
    out["tick_cpu_ms"] = cpu;
    std::vector<double> ms;
    for (int i = 0; i < pairs + 2; ++i) {
      const auto start = Clock::now();
      (void)session.predict_pair(images.views[(i + 1) % 8], images.views[0]);
      if (i >= 2) ms.push_back(ms_since(start));
    }
    out["pair_ms_median"] = percentile(ms, 0.5);
    std::cerr << "  tick " << median << " ms (p99 " << p99 << "), pair " << out["pair_ms_median"]
              << " ms\n";
  }
  for (const nn::HeadPrecision precision : {nn::HeadPrecision::Bf16, nn::HeadPrecision::Int8}) {
    // The same ticks with the head stored narrower, and what that costs in accuracy: the largest
    // output difference from the float32 pair forward over the sample images (random weights:
    // docs/network.md has the same figure for a trained model).
    const std::string name(nn::head_precision_name(precision));
    nn::InferenceSession session(model, {.threads = threads, .head_precision = precision});
    session.set_target(images.views[0]);
    const auto [median, p99, cpu] = time_ticks(session, images, ticks);
    double worst = 0;
    for (int i = 1; i < 8; ++i) {
      const auto narrow = session.predict(images.views[i]);
      const auto exact = session.predict_pair(images.views[i], images.views[0]);
      for (int k = 0; k < 4; ++k) worst = std::max(worst, double(std::abs(narrow[k] - exact[k])));
    }
    out["tick_" + name + "_ms_median"] = median;
    out["tick_" + name + "_ms_p99"] = p99;
    out["tick_" + name + "_cpu_ms"] = cpu;
    out[name + "_max_abs_output_error"] = worst;
    std::cerr << "  " << name << " head: tick " << median << " ms (p99 " << p99
              << "), max |error| " << worst << "\n";
  }
  if (threads > 1) {
    // One core, as a robot PC beside its real-time loop has: float32 and the int8 head.
    for (const nn::HeadPrecision precision : {nn::HeadPrecision::F32, nn::HeadPrecision::Int8}) {
      const std::string name(nn::head_precision_name(precision));
      nn::InferenceSession session(model, {.threads = 1, .head_precision = precision});
      session.set_target(images.views[0]);
      const auto [median, p99, cpu] = time_ticks(session, images, ticks);
      out["tick_1thread_" + name + "_ms_median"] = median;
      out["tick_1thread_" + name + "_ms_p99"] = p99;
      std::cerr << "  one thread, " << name << " head: tick " << median << " ms (p99 " << p99
                << ")\n";
    }
  }
  if (options.profile) out["profile"] = profile_preset(model, images, threads, ticks);
  {
    // A training step as the trainer runs it: zero the gradients, forward + backward on a batch
    // of 256 pairs sharing the target image, one Adam update.
    nn::Model trained = model;
    Images current(batch, a, 3);
    std::vector<std::array<float, 4>> labels(batch, {0.5f, 0.5f, 0.5f, 0.5f});
    const nn::ImageView target[1] = {images.views[0]};
    nn::TrainingSession session(a, {}, {.threads = threads, .profile = options.profile});
    nn::Gradients gradients(a);
    nn::Adam adam(trained.weights);
    std::vector<double> ms;
    double cpu0 = 0;
    for (int step = 0; step < train_steps + 1; ++step) {
      if (step == 1) {
        cpu0 = process_cpu_s();
        session.reset_profile();  // the first step sized the workspace
      }
      const auto start = Clock::now();
      gradients.set_zero();
      session.forward_backward(trained.weights, {current.views, target, labels}, gradients, step);
      adam.step(trained.weights, gradients, threads);
      if (step > 0) ms.push_back(ms_since(start));  // the first step sizes the workspace
    }
    const double step_ms = percentile(ms, 0.5);
    out["train_cpu_ms_per_pair"] = (process_cpu_s() - cpu0) * 1e3 / (double(train_steps) * batch);
    out["train_step_ms_median"] = step_ms;
    out["train_pairs_per_s"] = batch / (step_ms / 1000.0);
    out["train_batch"] = batch;
    if (options.profile) {
      const nn::SessionProfile p = session.profile();
      out["profile"]["training"] = stages_json(p);
      std::cerr << "  training step profile (" << threads << " threads, ms per step, the "
                << "optimiser excluded):\n";
      print_stages(p, "forward_backward");
    }
    std::cerr << "  training: " << step_ms << " ms per step of " << batch
              << " pairs = " << out["train_pairs_per_s"] << " pairs/s\n";
  }
  out["input_size"] = a.input_size;
  out["pixel_format"] = std::string(nn::pixel_format_name(a.pixel_format));
  out["width_multiplier"] = a.width_multiplier;
  out["parameters"] = a.parameter_count();
  out["ticks"] = ticks;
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
