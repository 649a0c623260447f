#include "seegrasp/report/demo_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace seegrasp::report {

namespace {

namespace fs = std::filesystem;

// A value with `format`, or "-" when it is not a number (not applicable, not measured).
std::string cell(double value, const char* format, double scale = 1.0) {
  if (!std::isfinite(value)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, format, value * scale);
  return b;
}

const EvaluationRow* find(const DemoReport& report, const std::string& name) {
  for (const EvaluationRow& row : report.evaluations) {
    if (row.name == name) return &row;
  }
  return nullptr;
}

void write_steps(const DemoReport& report, std::ostringstream& r) {
  r << "## Steps\n\n| step | wall time |\n|---|---|\n";
  for (const StepTime& s : report.steps) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f s", s.seconds);
    r << "| " << s.step << " | "
      << (s.seconds < 0 ? std::string("reused (--reuse)") : std::string(b)) << " |\n";
  }
  r << "\nModel: `model.safetensors`, "
    << (report.model.empty() ? std::string("the quick network trained on `dataset.h5`")
                             : report.model)
    << ". Dataset: `dataset.h5`. Each evaluation's full report: `eval/<name>.json`.\n\n";
}

void write_results(const DemoReport& report, std::ostringstream& r) {
  r << "## Results (" << report.episodes << " episodes each, held-out seed " << report.seed
    << ")\n\n"
    << "Physical grasps: the Franka Hand's fingers in Bullet grasp with 20 N, the arm lifts 10 cm "
       "at 5 cm/s and holds 2 s; success = lifted (the object 8 cm up, in both pads). Knocked: "
       "pushed more than 1 cm before the grasp closed, lifted or not. Time to lift: from the "
       "start until the object is 8 cm up (median, p10-p90 of the lifted episodes). Contact before "
       "grasp: each episode's largest contact force (a pad or the hand on the object, the hand on "
       "the table) before the grasp was triggered.\n\n"
    << "| evaluation | success | knocked | time to lift (s) | push before grasp, median (mm) | "
       "pad force (N) | contact before grasp, p90 / max (N) | final error median (mm) | time to converge (s) | at target | "
       "gamma median at target (mm/s) | \\|e_w\\| median at target | synergy rank corr. | "
       "synergy far max | outcomes |\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const EvaluationRow& row : report.evaluations) {
    const eval::Aggregate& a = row.aggregate;
    std::string lift = cell(a.time_to_lift_s_median, "%.2f");
    if (std::isfinite(a.time_to_lift_s_p10)) {
      lift += " (" + cell(a.time_to_lift_s_p10, "%.2f") + "-" + cell(a.time_to_lift_s_p90, "%.2f") +
              ")";
    }
    r << "| " << row.title << " | " << cell(a.success_rate, "%.0f%%", 100.0) << " (" << a.successes
      << "/" << a.episodes << ") | " << cell(a.knocked_rate, "%.0f%%", 100.0) << " | " << lift
      << " | " << cell(a.displacement_before_grasp_mm_median, "%.2f") << " | "
      << cell(a.grasp_force_n_median, "%.1f") << " | "
      << cell(a.contact_force_before_grasp_n_p90, "%.0f") << " / "
      << cell(a.contact_force_before_grasp_n_max, "%.0f") << " | "
      << cell(a.final_error_mm_median, "%.2f")
      << " | " << cell(a.time_to_converge_s_median, "%.2f") << " | "
      << a.at_target << "/" << a.at_target + a.not_at_target << " | "
      << cell(a.gamma_at_target_median, "%.2f", 1e3) << " | "
      << cell(a.ew_abs_at_target_median, "%.4f") << " | "
      << cell(a.synergy_rank_correlation_mean, "%+.2f") << " | " << cell(a.synergy_max_far, "%.2f")
      << " | ";
    std::vector<std::pair<std::string, int>> outcomes = a.outcomes;
    std::sort(outcomes.begin(), outcomes.end());
    std::string text;
    for (const auto& [name, count] : outcomes) {
      text += (text.empty() ? "" : ", ") + name + " " + std::to_string(count);
    }
    r << text << " |\n";
  }
  r << "\ngamma and e_w are the policy's own output at the target (paper 5.5's definition), over "
       "the episodes that reached it (at target: the arm stopped there, converged or at "
       "standstill); the others are failures and counted beside them: at the convergence "
       "tick in the normal runs (so gamma < the 25 mm/s stop speed by construction, and e_w is "
       "how far the gripper still had to close: the sequential and IBVS baselines hold it "
       "pre-shaped, 10 mm wider than the object, until then), at standstill in the precision "
       "runs (paper 5.5, Table 1). Synergy rank correlation: Spearman between s = v_g / v_a and "
       "the distance to the grasp pose, per episode, averaged (negative = the synergy grows as "
       "the distance shrinks); \"far max\": the largest s farther than 2 cm (the pre-shaped "
       "baselines close from 80 mm to their pre-shape at the start, far away).\n\n";
}

void write_targets(const DemoReport& report, std::ostringstream& r) {
  const QuickModelTargets& t = report.targets;
  auto value = [&](const std::string& name, double eval::Aggregate::*field) {
    const EvaluationRow* row = find(report, name);
    return row != nullptr ? row->aggregate.*field : NAN;
  };
  // `row`: the evaluation the figure comes from; run but without the figure (no episode reached
  // the target) is a miss, not "not run".
  auto line = [&](const std::string& target, const std::string& goal, double measured,
                  const char* format, bool met, const std::string& row) {
    char b[64];
    if (std::isnan(measured)) {
      std::snprintf(b, sizeof b, "-");
    } else {
      std::snprintf(b, sizeof b, format, measured);
    }
    const bool ran = find(report, row) != nullptr;
    r << "| " << target << " | " << goal << " | " << b << " | "
      << (!ran                     ? "not run"
          : std::isnan(measured)   ? "**missed** (no episode reached it)"
          : met                    ? "met"
                                   : "**missed**")
      << " |\n";
  };
  auto goal = [](const char* format, double v) {
    char b[64];
    std::snprintf(b, sizeof b, format, v);
    return std::string(b);
  };
  r << "## Targets for the quick model\n\n"
    << "The targets are stated for " << t.episodes << " episodes each; these use the demo's "
    << report.episodes << " (`seegrasp eval --episodes " << t.episodes << "` for the full count). "
    << "In the precision runs the policy's gamma and e_w are read at standstill, over the "
       "episodes that came to rest there; the others are failures, counted in the at-target "
       "column.\n\n"
    << "| target | goal | measured | |\n|---|---|---|---|\n";
  using A = eval::Aggregate;
  const double static_success = value("policy_static", &A::success_rate);
  line("static, sphere: lifted", goal(">= %.0f%%", 100 * t.static_success), 100 * static_success,
       "%.1f%%", static_success >= t.static_success, "policy_static");
  const double knocked = value("policy_static", &A::knocked_rate);
  line("static: knocked before the grasp", goal("<= %.0f%%", 100 * t.static_knocked),
       100 * knocked, "%.1f%%", knocked <= t.static_knocked, "policy_static");
  const double side = value("policy_side", &A::success_rate);
  line("side scenario: lifted", goal(">= %.0f%%", 100 * t.side_success), 100 * side, "%.1f%%",
       side >= t.side_success, "policy_side");
  const double apple = value("policy_apple", &A::success_rate);
  line("apple-like body: lifted", goal(">= %.0f%%", 100 * t.apple_success), 100 * apple, "%.1f%%",
       apple >= t.apple_success, "policy_apple");
  const double error = value("policy_static", &A::final_error_mm_median);
  line("final position error, median", goal("<= %g mm", t.final_error_mm), error, "%.2f mm",
       error <= t.final_error_mm, "policy_static");
  const double gamma = value("policy_precision", &A::gamma_at_target_median);
  line("precision: gamma median at the target", goal("<= %g mm/s", t.precision_gamma * 1e3),
       gamma * 1e3, "%.2f mm/s", gamma <= t.precision_gamma, "policy_precision");
  const double ew = value("policy_precision", &A::ew_abs_at_target_median);
  line("precision: \\|e_w\\| median at the target", goal("<= %g", t.precision_ew), ew, "%.4f",
       ew <= t.precision_ew, "policy_precision");
  const double dynamic = value("policy_dynamic", &A::success_rate);
  line("dynamic 3 cm/s: lifted", goal(">= %.0f%%", 100 * t.dynamic_success), 100 * dynamic,
       "%.1f%%", dynamic >= t.dynamic_success, "policy_dynamic");
  const double fast = value("policy_dynamic_fast", &A::success_rate);
  line("dynamic 6 cm/s: lifted", goal(">= %.0f%%", 100 * t.dynamic_fast_success), 100 * fast,
       "%.1f%%", fast >= t.dynamic_fast_success, "policy_dynamic_fast");
  const double clutter = value("policy_clutter", &A::success_rate);
  line("clutter: lifted", goal(">= %.0f%%", 100 * t.clutter_success), 100 * clutter, "%.1f%%",
       clutter >= t.clutter_success, "policy_clutter");
  const double disturbed = value("policy_clutter", &A::neighbour_disturbed_rate);
  line("clutter: neighbour disturbed", goal("<= %.0f%%", 100 * t.clutter_disturbed),
       100 * disturbed, "%.1f%%", disturbed <= t.clutter_disturbed, "policy_clutter");
  const double rank = value("policy_static", &A::synergy_rank_correlation_mean);
  line("synergy grows as distance shrinks (Spearman)", "< 0", rank, "%+.2f", rank < 0,
       "policy_static");
  const double policy_lift = value("policy_static", &A::time_to_lift_s_median);
  const double sequential_lift = value("sequential_static", &A::time_to_lift_s_median);
  char b[160];
  std::snprintf(b, sizeof b, "%.2f s vs %.2f s", policy_lift, sequential_lift);
  r << "| time to lift, policy vs pre-shaped sequential (medians) | measured | "
    << (std::isnan(policy_lift) || std::isnan(sequential_lift) ? std::string("-") : std::string(b))
    << " | |\n";
  r << "\nThe tilt experiment (paper 5.6) is a geometric one of the virtual gripper: `seegrasp "
       "eval --model model.safetensors --gripper virtual --tilt 0,15,30,45,60 --plots DIR` "
       "(docs/evaluation.md). The cylinder and the box: `--objects cylinder` / `box` (not trained "
       "on).\n\n";
}

void write_media(const fs::path& dir, std::ostringstream& r) {
  r << "## Figures\n\n";
  const std::pair<const char*, const char*> figures[] = {
      {"figures/synergy.png", "Synergy against distance, policy and sequential (paper Fig. 11)"},
      {"figures/policy_static_trajectories_3d.png", "End-effector trajectories, static (Fig. 5)"},
      {"figures/policy_static_control_signals.png", "Control signals, static (Fig. 7)"},
      {"figures/policy_dynamic_trajectories_3d.png", "Trajectories, dynamic (Fig. 6)"},
      {"figures/policy_dynamic_control_signals.png", "Control signals, dynamic (Fig. 8)"},
      {"figures/ibvs_static_trajectories_3d.png", "IBVS trajectories, static"},
  };
  for (const auto& [file, caption] : figures) {
    if (fs::exists(dir / file)) {
      r << "### " << caption << "\n\n![" << caption << "](" << file << ")\n\n";
    }
  }
  r << "Each PNG has the CSV of its series beside it.\n\n## Video\n\n";
  if (fs::exists(dir / "episode.mp4")) {
    r << "[episode.mp4](episode.mp4): policy, static scenario, episode 0: the approach, the "
         "grasp, the lift and the hold. Left: an external view (simplified: the arm's links as "
         "lines, the fingers at their opening around the TCP, the object as its bounding "
         "circle); right: what the camera sees (the object mask, target disc outlined) and the "
         "iconic image the controller fed the network; bottom: the command, the fingers' width "
         "and the pad force.\n";
  }
}

}  // namespace

std::string demo_report_markdown(const DemoReport& report, const fs::path& dir) {
  std::ostringstream r;
  r << "# seegrasp demo\n\n"
    << "Everything below was produced by `" << report.command
    << "` on this machine: expert demonstrations in simulation, the quick network trained on "
       "them, and closed-loop evaluations in the simulated Panda through the public controller "
       "API (25 Hz `Controller`, 1 kHz `CommandFilter`). Definitions: docs/evaluation.md.\n\n";
  if (!report.cell.empty()) r << "The cell: " << report.cell << ".\n\n";
  write_steps(report, r);
  write_results(report, r);
  write_targets(report, r);
  write_media(dir, r);
  return r.str();
}

}  // namespace seegrasp::report
