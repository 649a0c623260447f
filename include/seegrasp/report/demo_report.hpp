#pragma once
// The markdown report of `seegrasp demo` (DIR/report.md): what ran and how long it took, one row
// per evaluation, the quick model's targets against what was measured, and links to the figures
// and the video that exist in the demo's folder.
//
//   report::DemoReport r{.command = "seegrasp demo --out demo", .episodes = 40};
//   r.evaluations.push_back({"policy_static", "policy, static", aggregate});
//   write_file_atomically("demo/report.md", report::demo_report_markdown(r, "demo"));
//
// Threading: pure function of its arguments (and of which files exist in `dir`).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "seegrasp/eval/evaluation.hpp"

namespace seegrasp::report {

// One step of the demo and its wall time.
struct StepTime {
  std::string step;     // "generate dataset.h5", ...
  double seconds = -1;  // s; < 0: skipped because its output existed (--reuse)
};

// One evaluation of the demo. The names the targets look up are "policy_static",
// "policy_dynamic", "policy_dynamic_fast", "policy_clutter", "policy_side", "policy_apple",
// "policy_precision" and "sequential_static".
struct EvaluationRow {
  std::string name;   // file stem of eval/<name>.json
  std::string title;  // "policy, static"
  eval::Aggregate aggregate;
};

// What the quick model is expected to reach (docs/evaluation.md); each target is "missed" in the
// report when the measurement does not meet it and "not run" when its evaluation is absent.
struct QuickModelTargets {
  int episodes = 200;              // the episode count the targets are stated for
  // Success = lifted with the physical hand (grasp_program.hpp).
  double static_success = 0.95;    // policy, static sphere: success rate >=
  double static_knocked = 0.02;    // policy, static: knocked rate <=
  double side_success = 0.95;      // policy, side scenario: success rate >=
  double apple_success = 0.95;     // policy, static apple-like body: success rate >=
  double final_error_mm = 3.0;     // policy, static: final position error median <= (mm)
  double precision_gamma = 0.002;  // policy, precision protocol: gamma median at the target <= (m/s)
  double precision_ew = 0.005;     // policy, precision protocol: |e_w| median at the target <=
  double dynamic_success = 0.90;   // policy, dynamic 3 cm/s: success rate >=
  double dynamic_fast_success = 0.80;  // policy, dynamic 6 cm/s: success rate >=
  double clutter_success = 0.90;       // policy, clutter: success rate >=
  double clutter_disturbed = 0.05;     // policy, clutter: neighbour disturbed rate <=
  // Also: the synergy grows as the distance shrinks (Spearman < 0), and the sequential baseline
  // closes nothing before it arrives (synergy farther than 2 cm = 0).
};

struct DemoReport {
  std::string command;     // the command line that produced it, e.g. "seegrasp demo --out demo"
  std::string cell;        // the cell the evaluations ran in, in words ("" = not stated)
  // How model.safetensors was made, in words ("" = the quick network trained on dataset.h5).
  std::string model;
  int episodes = 0;        // per evaluation
  std::uint64_t seed = 0;  // the evaluations' (held-out) seed
  std::vector<StepTime> steps;
  std::vector<EvaluationRow> evaluations;  // in table order; those not run are left out
  QuickModelTargets targets;
};

// The report's markdown. `dir` is the demo's folder: figures/<...>.png and episode.mp4 are linked
// when they exist there.
std::string demo_report_markdown(const DemoReport& report, const std::filesystem::path& dir);

}  // namespace seegrasp::report
