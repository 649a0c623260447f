#pragma once
// The sections of `seegrasp bench`'s JSON report, in report order. Each section measures one
// module's workloads (bench/*_workloads.hpp, shared with the Google Benchmark programs in bench/)
// and returns its part of the report. The CLI (src/cli/bench.cpp) parses the options, picks
// sections and prints the report.
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace seegrasp::bench {

struct Options {
  std::string preset = "all";  // network presets to time: paper, paper_128, quick or all
  int threads = 0;             // OpenMP threads; 0 = all cores
  bool quick = false;          // fewer repetitions (a smoke test, not for quoting)
  bool profile = false;        // also time every stage of a tick and of a training step
  bool training_only = false;  // presets: only the training figures (no ticks)
  std::filesystem::path model, dataset;  // a trained model and its dataset (precision section)
  // Runs the presets section for one preset in a fresh process and returns its entry, so that
  // each preset's peak_rss_mb is its own (the CLI re-runs itself). Empty: all in this process.
  std::function<nlohmann::json(const std::string& preset)> preset_in_child;
};

struct Section {
  std::string name;  // "presets", "sim", "generate", "control", "precision"
  nlohmann::json (*run)(const Options& options);
};

// Those whose modules are built, in report order.
const std::vector<Section>& sections();

}  // namespace seegrasp::bench
