// `seegrasp bench`: speed figures as one JSON report. The measurements are bench/'s (the same
// workloads as the Google Benchmark programs there); this file parses the options, runs the
// chosen sections and prints the report. With --preset all each network preset runs in its own
// child process, so that its peak RSS is its own.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "vocabulary.hpp"
#include "measure.hpp"
#include "sections.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#if defined(SEEGRASP_HAVE_NN)
#include "seegrasp/nn/kernels.hpp"
#include "seegrasp/nn/threads.hpp"
#endif

extern char** environ;

namespace seegrasp::cli {
namespace {

struct BenchOptions {
  bench::Options measure;
  std::filesystem::path json;         // also write the report here
  std::vector<std::string> sections;  // report sections to run ("presets", "sim", ...); empty = all
};

// Runs `seegrasp bench --preset NAME` in a child process and returns its preset object.
nlohmann::json bench_preset_in_child(const std::string& name, const bench::Options& options) {
  const auto json = std::filesystem::temp_directory_path() /
                    ("seegrasp-bench-" + std::to_string(getpid()) + "-" + name + ".json");
  std::vector<std::string> args = {"/proc/self/exe", "bench",
                                   "--sections",     "presets",
                                   "--preset",       name,
                                   "--threads",      std::to_string(options.threads),
                                   "--json",         json.string()};
  if (options.quick) args.push_back("--quick");
  if (options.profile) args.push_back("--profile");
  if (options.training_only) args.push_back("--training-only");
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

void run_bench(const BenchOptions& options) {
  bench::Options measure = options.measure;
  measure.preset_in_child = [&](const std::string& name) {
    return bench_preset_in_child(name, options.measure);
  };
  nlohmann::json report;
#if defined(SEEGRASP_HAVE_NN)
  report["threads"] = measure.threads > 0 ? measure.threads : nn::default_threads();
#else
  report["threads"] = measure.threads;
#endif
  report["load_average_1min_at_start"] = bench::load_average();
#if defined(SEEGRASP_HAVE_NN)
  report["kernels"] = nn::kernel_report();
  std::cerr << "kernels: " << nn::kernel_report() << "\n";
#endif
  const auto& sections = bench::sections();
  for (const auto& wanted : options.sections) {
    const bool known = std::any_of(sections.begin(), sections.end(),
                                   [&](const bench::Section& s) { return s.name == wanted; });
    if (!known) throw ConfigError("bench: --sections names \"" + wanted + "\", not built in");
  }
  for (const bench::Section& section : sections) {
    const bool selected =
        options.sections.empty() || std::find(options.sections.begin(), options.sections.end(),
                                              section.name) != options.sections.end();
    if (selected) report[section.name] = section.run(measure);
  }
  const std::string text = report.dump(2) + "\n";
  std::cout << text;
  if (!options.json.empty()) write_json_output(options.json, text);
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto options = std::make_shared<BenchOptions>();
  auto* cmd = app.add_subcommand(
      "bench",
      "Measure speed and print a JSON report. Sections: presets (the network presets with random "
      "weights: control tick median/p99 in float32 and with bfloat16 and int8 heads, on the given "
      "threads and on one, full pair forward, training throughput at batch 256 with Adam in "
      "fp32 and, where the CPU has AVX-512 BF16, in bf16 mixed precision, the measured "
      "multiply-add peak, peak memory), sim (one simulated control "
      "tick: 10 physics substeps + kinematics + controller + mask + iconic image, one core), "
      "generate (expert demonstrations written to a scratch HDF5 file, pairs/s), control (the "
      "controller's tick with the paper network on one core, and the 1 kHz filter), precision "
      "(with --model and --dataset: what the bf16 and int8 heads change in a trained model's "
      "outputs on held-out images). --profile adds every stage of a tick and of a training "
      "step. Each presets figure is repeated until enough samples ran while no other process "
      "held a core (the kernel's run-queue wait per thread); the report's *_contention objects "
      "say how many did, and \"contended\": true marks a figure that had too few. Run on an "
      "idle machine; all sections take several minutes.");
  cmd->add_option("--json", options->json, "Also write the JSON report to this file");
  cmd->add_option("--preset", options->measure.preset,
                  "paper (224 RGB), paper_128 (the paper network at 128x128), quick, or all "
                  "(each in its own process, so peak_rss_mb is per preset)")
      ->default_val("all")
      ->check(CLI::IsMember({"all", "paper", "paper_128", "quick"}));
  cmd->add_option("--threads", options->measure.threads, "OpenMP threads; 0 = all cores")
      ->default_val(0)
      ->check(CLI::Range(0, 256));
  cmd->add_option("--sections", options->sections,
                  "Only these sections (comma-separated): presets, sim, generate, control, "
                  "precision")
      ->delimiter(',');
  cmd->add_flag("--quick", options->measure.quick,
                "Fewer repetitions (50 ticks, 1 training step): a smoke test");
  cmd->add_flag("--training-only", options->measure.training_only,
                "presets section: only the training steps (fp32, and bf16 where the CPU has "
                "AVX-512 BF16), no ticks");
  cmd->add_option("--model", options->measure.model,
                  "precision section: a trained model; with --dataset, the bf16 and int8 heads' "
                  "output differences from float32 on its held-out images (mask/valid)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--dataset", options->measure.dataset,
                  "precision section: the model's dataset (.h5)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--profile", options->measure.profile,
                "Also time every stage of a tick (each convolution's input transform, products, "
                "output transform and barrier wait, the pools, each head layer) and of a "
                "training step (with each stage's GFLOP/s against the measured peak) and print "
                "the tables; the presets section's \"profile\" objects hold them");
  cmd->callback([options] { run_bench(*options); });
}

}  // namespace seegrasp::cli
