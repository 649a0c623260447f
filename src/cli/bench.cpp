// `seegrasp bench`: the speed figures of issue 2 (tick latency, pair forward, training throughput,
// peak memory) for each network preset, as one JSON report. With --preset all each preset runs in
// its own child process, so that its peak RSS is its own.
#include "bench.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>

#include "command.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

#ifdef SEEGRASP_HAVE_NN
#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/kernels.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/optimizer.hpp"
#include "seegrasp/nn/threads.hpp"
#include "seegrasp/nn/training_session.hpp"
#endif

extern char** environ;

namespace seegrasp::cli {

std::vector<std::pair<std::string, BenchSection>>& bench_sections() {
  static std::vector<std::pair<std::string, BenchSection>> sections;
  return sections;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - double(lo)) * (v[hi] - v[lo]);
}

// Seconds of CPU time used by the whole process (all threads) so far. On a shared machine it is
// a steadier measure of work than wall time (with 1 thread it is the work itself; with more it
// also counts time spent spinning at barriers).
double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

double load_average() {
  std::ifstream in("/proc/loadavg");
  double one = -1;
  in >> one;
  return one;
}

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

#ifdef SEEGRASP_HAVE_NN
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
  for (const auto& s : p.stages) {
    if (s.wall_max_ms == 0 && s.cpu_ms == 0) continue;
    std::fprintf(stderr, "    %-22s wall %7.3f  max %7.3f  cpu %7.3f\n", s.stage.c_str(),
                 s.wall_ms, s.wall_max_ms, s.cpu_ms);
  }
  std::fprintf(stderr, "    %-22s wall %7.3f\n", "whole tick", p.wall_ms);
  return {{"tick", stages_json(p)}};
}

nlohmann::json bench_preset(const std::string& name, const BenchOptions& options) {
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
      for (const auto& s : p.stages) {
        if (s.wall_max_ms == 0 && s.cpu_ms == 0) continue;
        std::fprintf(stderr, "    %-26s wall %8.1f  max %8.1f  cpu %8.1f\n", s.stage.c_str(),
                     s.wall_ms, s.wall_max_ms, s.cpu_ms);
      }
      std::fprintf(stderr, "    %-26s wall %8.1f\n", "forward_backward", p.wall_ms);
    }
    std::cerr << "  training: " << step_ms << " ms per step of " << batch
              << " pairs = " << out["train_pairs_per_s"] << " pairs/s\n";
  }
  out["input_size"] = a.input_size;
  out["pixel_format"] = std::string(nn::pixel_format_name(a.pixel_format));
  out["width_multiplier"] = a.width_multiplier;
  out["parameters"] = a.parameter_count();
  out["ticks"] = ticks;
  out["peak_rss_mb"] = peak_rss_mb();
  return out;
}

// Runs `seegrasp bench --preset NAME` in a child process and returns its preset object.
nlohmann::json bench_preset_in_child(const std::string& name, const BenchOptions& options) {
  const auto json = std::filesystem::temp_directory_path() /
                    ("seegrasp-bench-" + std::to_string(getpid()) + "-" + name + ".json");
  std::vector<std::string> args = {"/proc/self/exe", "bench",
                                   "--sections",     "presets",
                                   "--preset",       name,
                                   "--threads",      std::to_string(options.threads),
                                   "--json",         json.string()};
  if (options.quick) args.push_back("--quick");
  if (options.profile) args.push_back("--profile");
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  // The child's report goes to its --json file; its stdout copy is not wanted here.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw Error("bench: cannot start a child process for preset " + name);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw Error("bench: the child process for preset " + name + " failed");
  }
  const auto report = nlohmann::json::parse(read_file(json, 1 << 20));
  std::filesystem::remove(json);
  return report.at("presets").at(name);
}

nlohmann::json bench_network(const BenchOptions& options) {
  nlohmann::json presets = nlohmann::json::object();
  if (options.preset == "all") {
    for (const auto& name : kPresets) presets[name] = bench_preset_in_child(name, options);
  } else {
    presets[options.preset] = bench_preset(options.preset, options);
  }
  return presets;
}

SEEGRASP_BENCH_SECTION("presets", bench_network)
#endif

void run_bench(const BenchOptions& options) {
  nlohmann::json report;
#ifdef SEEGRASP_HAVE_NN
  report["threads"] = options.threads > 0 ? options.threads : nn::default_threads();
#else
  report["threads"] = options.threads;
#endif
  report["load_average_1min_at_start"] = load_average();
#ifdef SEEGRASP_HAVE_NN
  report["kernels"] = nn::kernel_report();
  std::cerr << "kernels: " << nn::kernel_report() << "\n";
#endif
  for (const auto& wanted : options.sections) {
    const bool known = std::any_of(bench_sections().begin(), bench_sections().end(),
                                   [&](const auto& entry) { return entry.first == wanted; });
    if (!known) throw ConfigError("bench: --sections names \"" + wanted + "\", not built in");
  }
  for (const auto& [name, section] : bench_sections()) {
    const bool selected = options.sections.empty() ||
                          std::find(options.sections.begin(), options.sections.end(), name) !=
                              options.sections.end();
    if (selected) report[name] = section(options);
  }
  const std::string text = report.dump(2) + "\n";
  std::cout << text;
  if (!options.json.empty()) write_file_atomically(options.json, text);
}

void add_bench(CLI::App& app) {
  auto options = std::make_shared<BenchOptions>();
  auto* cmd = app.add_subcommand(
      "bench",
      "Measure speed and print a JSON report. Sections: presets (the network presets with random "
      "weights: control tick median/p99 in float32 and with bfloat16 and int8 heads, on the given "
      "threads and on one, full pair forward, "
      "training throughput at batch 256 with Adam, peak memory), sim (one simulated control "
      "tick: 10 physics substeps + kinematics + controller + mask + iconic image, one core), "
      "generate (expert demonstrations written to a scratch HDF5 file, pairs/s), control (the "
      "controller's tick with the paper network on one core, and the 1 kHz filter), precision "
      "(with --model and --dataset: what the bf16 and int8 heads change in a trained model's "
      "outputs on held-out images). --profile adds every stage of a tick and of a training "
      "step. Run on an idle machine; all sections take several minutes.");
  cmd->add_option("--json", options->json, "Also write the JSON report to this file");
  cmd->add_option("--preset", options->preset,
                  "paper (224 RGB), paper_128 (the paper network at 128x128), quick, or all "
                  "(each in its own process, so peak_rss_mb is per preset)")
      ->default_val("all")
      ->check(CLI::IsMember({"all", "paper", "paper_128", "quick"}));
  cmd->add_option("--threads", options->threads, "OpenMP threads; 0 = all cores")
      ->default_val(0)
      ->check(CLI::Range(0, 256));
  cmd->add_option("--sections", options->sections,
                  "Only these sections (comma-separated): presets, sim, generate, control, "
                  "precision")
      ->delimiter(',');
  cmd->add_flag("--quick", options->quick,
                "Fewer repetitions (50 ticks, 1 training step): a smoke test");
  cmd->add_option("--model", options->model,
                  "precision section: a trained model; with --dataset, the bf16 and int8 heads' "
                  "output differences from float32 on its held-out images (mask/valid)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--dataset", options->dataset, "precision section: the model's dataset (.h5)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--profile", options->profile,
                "Also time every stage of a tick (each convolution's input transform, products, "
                "output transform and barrier wait, the pools, each head layer) and print the "
                "table; the presets section's \"profile\" object holds it");
  cmd->callback([options] { run_bench(*options); });
}

}  // namespace
}  // namespace seegrasp::cli

SEEGRASP_COMMAND(seegrasp::cli::add_bench)
