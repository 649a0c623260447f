// `seegrasp demo --out DIR`: the whole pipeline in one command, on a laptop-sized budget:
// expert demonstrations (quick preset images) -> the quick network trained on them -> closed-loop
// evaluations of the policy beside the sequential and IBVS baselines (static and dynamic, plus
// the precision protocol) -> DIR/report.md with the table, the figures and a video.
//
// It calls the same library entry points as `seegrasp generate`, `seegrasp train` and
// `seegrasp eval` (expert::generate_dataset, train::Trainer, eval::evaluate), so each step's
// output is what those commands would write. `--reuse` skips the steps whose outputs exist.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/eval/episode_video.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/eval/figures.hpp"
#include "seegrasp/expert/dataset_generation.hpp"
#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/nn/architecture.hpp"
#if defined(SEEGRASP_HAVE_TRAIN)
#include "seegrasp/train/trainer.hpp"
#endif

namespace seegrasp::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::json;

struct DemoOptions {
  fs::path out;
  bool reuse = false;
  std::uint64_t pairs = 16000;
  int epochs = 0;  // 0: the quick recipe's
  int episodes = 40;
  std::uint64_t seed = 0;
  int threads = 0;
};

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

void say(const std::string& text) {
  std::fprintf(stderr, "demo: %s\n", text.c_str());
  std::fflush(stderr);
}

// One evaluation of the demo.
struct Run {
  std::string name;  // file stem: policy_static, ...
  std::string title;
  eval::EvalConfig config;
};

std::vector<Run> demo_runs(const fs::path& model, int episodes, int threads) {
  auto make = [&](eval::ControllerKind kind, eval::Scenario scenario, bool precision) {
    eval::EvalConfig c;
    c.controller = kind;
    c.scenario = scenario;
    c.precision = precision;
    c.model = model;
    c.episodes = episodes;
    c.seed = 1000;  // held out: starts differ from the dataset's (eval_config.hpp)
    c.threads = threads;
    c.image_size = 96;  // the quick network's input, for the baselines too
    c.max_time_s = precision ? 12.0 : scenario == eval::Scenario::Dynamic ? 10.0 : 8.0;
    c.target_speed = 0.03;
    return c;
  };
  using eval::ControllerKind;
  using eval::Scenario;
  return {
      {"policy_static", "policy, static",
       make(ControllerKind::Policy, Scenario::StaticTable, false)},
      {"sequential_static", "sequential, static",
       make(ControllerKind::Sequential, Scenario::StaticTable, false)},
      {"ibvs_static", "IBVS, static", make(ControllerKind::Ibvs, Scenario::StaticTable, false)},
      {"expert_static", "expert (upper bound), static",
       make(ControllerKind::Expert, Scenario::StaticTable, false)},
      {"policy_dynamic", "policy, dynamic 3 cm/s",
       make(ControllerKind::Policy, Scenario::Dynamic, false)},
      {"sequential_dynamic", "sequential, dynamic 3 cm/s",
       make(ControllerKind::Sequential, Scenario::Dynamic, false)},
      {"ibvs_dynamic", "IBVS, dynamic 3 cm/s",
       make(ControllerKind::Ibvs, Scenario::Dynamic, false)},
      {"policy_precision", "policy, precision protocol",
       make(ControllerKind::Policy, Scenario::StaticTable, true)},
      {"expert_precision", "expert, precision protocol",
       make(ControllerKind::Expert, Scenario::StaticTable, true)},
  };
}

std::string fmt(const Json& j, const char* key, const char* format, double scale = 1.0) {
  if (!j.contains(key) || j[key].is_null()) return "-";
  char b[64];
  std::snprintf(b, sizeof b, format, j[key].get<double>() * scale);
  return b;
}

Json read_json(const fs::path& p) {
  return Json::parse(read_file(p, 64u << 20));
}

void copy_atomically(const fs::path& from, const fs::path& to) {
  write_file_atomically(to, read_file(from, 4ull << 30));
}

std::string report(const DemoOptions& o, const std::vector<Run>& runs,
                   const std::vector<std::pair<std::string, double>>& timings,
                   const fs::path& dir) {
  std::ostringstream r;
  r << "# seegrasp demo\n\n"
    << "Everything below was produced by `seegrasp demo --out " << o.out.string()
    << "` on this machine: expert demonstrations in simulation, the quick network trained on "
       "them, and closed-loop evaluations in the simulated Panda through the public controller "
       "API (25 Hz `Controller`, 1 kHz `CommandFilter`). Definitions: docs/evaluation.md.\n\n";
  r << "## Steps\n\n| step | wall time |\n|---|---|\n";
  for (const auto& [step, seconds] : timings) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f s", seconds);
    r << "| " << step << " | "
      << (seconds < 0 ? std::string("reused (--reuse)") : std::string(b)) << " |\n";
  }
  r << "\nModel: `model.safetensors` (quick preset). Dataset: `dataset.h5`. Each evaluation's "
       "full report: `eval/<name>.json`.\n\n";

  r << "## Results (" << runs.front().config.episodes
    << " episodes each, held-out seed 1000)\n\n"
    << "| evaluation | success | final error median (mm) | time to converge (s) | time to grasp "
       "(s) | gamma mean (mm/s) | e_w mean | synergy rank corr. | synergy far max | outcomes |\n"
    << "|---|---|---|---|---|---|---|---|---|---|\n";
  std::vector<std::pair<std::string, Json>> loaded;
  for (const Run& run : runs) {
    const fs::path p = dir / "eval" / (run.name + ".json");
    if (!fs::exists(p)) continue;
    const Json j = read_json(p);
    loaded.emplace_back(run.name, j);
    r << "| " << run.title << " | " << fmt(j, "success_rate", "%.0f%%", 100.0) << " ("
      << j.value("successes", 0) << "/" << j.value("episodes", 0) << ") | "
      << fmt(j, "final_error_mm_median", "%.2f") << " | "
      << fmt(j, "time_to_converge_s_median", "%.2f") << " | "
      << fmt(j, "time_to_grasp_s_median", "%.2f") << " | " << fmt(j, "gamma_mean", "%.2f", 1e3)
      << " | " << fmt(j, "ew_mean", "%+.4f") << " | "
      << fmt(j, "synergy_rank_correlation_mean", "%+.2f") << " | "
      << fmt(j, "synergy_max_far", "%.2f") << " | ";
    std::string outcomes;
    if (j.contains("outcomes")) {
      for (const auto& [name, count] : j["outcomes"].items()) {
        outcomes += (outcomes.empty() ? "" : ", ") + name + " " + std::to_string(count.get<int>());
      }
    }
    r << outcomes << " |\n";
  }
  r << "\ngamma and e_w are the policy's own output at its last evaluation: at the convergence "
       "tick in the normal runs (so gamma < the 25 mm/s stop speed by construction, and e_w is "
       "how far the gripper still had to close: 1 for the sequential and IBVS baselines, whose "
       "gripper is open until then), at standstill in the precision runs (paper 5.5, Table 1). "
       "Synergy rank correlation: Spearman between s = v_g / v_a and the distance to the grasp "
       "pose, per episode, averaged (negative = the synergy grows as the distance shrinks); "
       "\"far max\": the largest s farther than 2 cm (0 = no closing before arrival).\n\n";

  auto value = [&](const std::string& name, const char* key) -> double {
    for (const auto& [n, j] : loaded) {
      if (n == name && j.contains(key) && !j[key].is_null()) return j[key].get<double>();
    }
    return NAN;
  };
  auto row = [&](const char* target, const char* goal, double measured, const char* format,
                 bool met) {
    char b[64];
    if (std::isnan(measured)) {
      std::snprintf(b, sizeof b, "-");
    } else {
      std::snprintf(b, sizeof b, format, measured);
    }
    r << "| " << target << " | " << goal << " | " << b << " | "
      << (std::isnan(measured) ? "not run" : met ? "met" : "**missed**") << " |\n";
  };
  r << "## Issue 7's targets for the quick model\n\n"
    << "The issue asks for 200 episodes per target; these use the demo's "
    << runs.front().config.episodes << " (`seegrasp eval --episodes 200` for the full count). "
    << "In the precision runs the policy's gamma and e_w are read at standstill, or at the end "
       "of the 12 s if the arm never came to rest (the outcomes column says which).\n\n"
    << "| target | goal | measured | |\n|---|---|---|---|\n";
  const double static_success = value("policy_static", "success_rate");
  row("static success", ">= 95%", 100 * static_success, "%.1f%%", static_success >= 0.95);
  const double error = value("policy_static", "final_error_mm_median");
  row("final position error, median", "<= 3 mm", error, "%.2f mm", error <= 3.0);
  const double gamma = value("policy_precision", "gamma_mean");
  row("precision: gamma mean", "<= 2 mm/s", gamma * 1e3, "%.2f mm/s", gamma <= 0.002);
  const double ew = value("policy_precision", "ew_abs_mean");
  row("precision: \\|e_w\\| mean", "<= 0.005", ew, "%.4f", ew <= 0.005);
  const double dynamic = value("policy_dynamic", "success_rate");
  row("dynamic 3 cm/s success", ">= 90%", 100 * dynamic, "%.1f%%", dynamic >= 0.90);
  const double rank = value("policy_static", "synergy_rank_correlation_mean");
  row("synergy grows as distance shrinks (Spearman)", "< 0", rank, "%+.2f", rank < 0);
  const double far = value("sequential_static", "synergy_max_far");
  row("sequential: synergy before arrival (> 2 cm)", "0", far, "%.3f", far == 0.0);
  r << "\nThe tilt target (30 deg, >= 90%) is not part of the demo: `seegrasp eval --model "
       "model.safetensors --tilt 0,15,30,45,60 --plots DIR` sweeps it with the Panda's fixed "
       "hand yaw, `--align-fingers` with the fingers closing along the slope's level line "
       "(docs/evaluation.md).\n\n";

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
    if (fs::exists(dir / file)) r << "### " << caption << "\n\n![" << caption << "](" << file << ")\n\n";
  }
  r << "Each PNG has the CSV of its series beside it.\n\n## Video\n\n";
  if (fs::exists(dir / "episode.mp4")) {
    r << "[episode.mp4](episode.mp4): policy, static scenario, episode 0. Left: an external view "
         "(simplified: the arm's links as lines, the virtual fingers at the grasp distance); "
         "right: what the camera sees (the ball mask, target disc outlined) and the iconic image "
         "the controller fed the network; bottom: the command.\n";
  }
  return r.str();
}

void run_demo(const DemoOptions& o) {
#if !defined(SEEGRASP_HAVE_TRAIN)
  (void)o;
  throw Error("seegrasp demo needs the train module: configure with it in SEEGRASP_MODULES");
#else
  const auto started = Clock::now();
  const fs::path dir = o.out;
  fs::create_directories(dir / "eval");
  fs::create_directories(dir / "figures");
  std::vector<std::pair<std::string, double>> timings;

  // ---- 1. expert demonstrations (seegrasp generate --preset quick) ----
  const fs::path dataset = dir / "dataset.h5";
  if (o.reuse && fs::exists(dataset)) {
    say("reusing " + dataset.string());
    timings.emplace_back("generate dataset.h5", -1);
  } else {
    const auto t = Clock::now();
    expert::GeneratorConfig g;
    const nn::Architecture quick = nn::Architecture::quick();
    g.image = {.size = quick.input_size, .channels = quick.input_channels()};
    g.world.camera.resolution = quick.input_size;
    g.validate();
    say("1/4 generating " + std::to_string(o.pairs) + " expert pairs -> " + dataset.string());
    Progress progress("generate", o.pairs, "pairs");
    expert::GenerationOptions go;
    go.pairs = o.pairs;
    go.seed = o.seed;
    go.threads = o.threads;
    go.on_progress = [&](const expert::GenerationProgress& p) {
      progress.update(p.pairs, std::to_string(p.demos) + " demos");
    };
    const expert::GenerationStats s = expert::generate_dataset(dataset, g, go);
    progress.finish(std::to_string(s.demos) + " demos");
    timings.emplace_back("generate dataset.h5", since(t));
  }

  // ---- 2. the quick network (seegrasp train --preset quick) ----
  const fs::path model = dir / "model.safetensors";
  if (o.reuse && fs::exists(model)) {
    say("reusing " + model.string());
    timings.emplace_back("train model.safetensors", -1);
  } else {
    const auto t = Clock::now();
    train::TrainerConfig c = train::TrainerConfig::for_preset("quick");
    c.dataset = dataset;
    c.run_dir = dir / "train";
    c.threads = o.threads;
    if (o.epochs > 0) c.epochs = o.epochs;
    // A run folder left by an interrupted demo continues where it stopped.
    c.resume = true;
    say("2/4 training the quick network (" + std::to_string(c.epochs) + " epochs) in " +
        c.run_dir.string());
    train::Trainer trainer(c);
    const train::TrainingSummary s = trainer.run();
    copy_atomically(c.run_dir / "model.safetensors", model);
    char b[128];
    std::snprintf(b, sizeof b, "trained %lld steps, best validation MSE %.5f",
                  static_cast<long long>(s.steps), s.best_valid_loss);
    say(b);
    timings.emplace_back("train model.safetensors", since(t));
  }

  // ---- 3. evaluations (seegrasp eval) ----
  const std::vector<Run> runs = demo_runs(model, o.episodes, o.threads);
  std::vector<std::pair<std::string, eval::Evaluation>> fresh;
  {
    const auto t = Clock::now();
    int i = 0;
    for (const Run& run : runs) {
      ++i;
      const fs::path json = dir / "eval" / (run.name + ".json");
      if (o.reuse && fs::exists(json)) {
        say("reusing " + json.string());
        continue;
      }
      say("3/4 evaluation " + std::to_string(i) + "/" + std::to_string(runs.size()) + ": " +
          run.title);
      Progress progress("eval " + run.name, static_cast<std::uint64_t>(run.config.episodes),
                        "episodes");
      eval::EvaluateOptions options;
      options.keep_traces = true;
      options.on_progress = [&](int done, int) { progress.update(static_cast<std::uint64_t>(done)); };
      eval::Evaluation e = eval::evaluate(run.config, options);
      char b[96];
      std::snprintf(b, sizeof b, "%d/%d", e.aggregate.successes, e.aggregate.episodes);
      progress.finish(std::string(b) + " grasped");
      eval::write_json(json, eval::to_json(e));
      fresh.emplace_back(run.name, std::move(e));
    }
    timings.emplace_back("evaluate (" + std::to_string(runs.size()) + " runs)", since(t));
  }

  // ---- 4. figures, video, report ----
  {
    const auto t = Clock::now();
    say("4/4 figures, video and report");
    auto find = [&](const std::string& name) -> const eval::Evaluation* {
      for (const auto& [n, e] : fresh) {
        if (n == name) return &e;
      }
      return nullptr;
    };
    for (const char* name : {"policy_static", "policy_dynamic", "ibvs_static"}) {
      if (const eval::Evaluation* e = find(name)) {
        eval::write_episode_figures(*e, dir / "figures", std::string(name) + "_");
      }
    }
    const eval::Evaluation* policy = find("policy_static");
    const eval::Evaluation* sequential = find("sequential_static");
    const eval::Evaluation* ibvs = find("ibvs_static");
    if (policy && sequential) {
      std::vector<std::pair<std::string, const eval::Evaluation*>> curves = {
          {"policy", policy}, {"sequential", sequential}};
      if (ibvs) curves.emplace_back("ibvs", ibvs);
      eval::write_synergy_figure(curves, dir / "figures" / "synergy.png");
    }
    const fs::path video = dir / "episode.mp4";
    if (!(o.reuse && fs::exists(video))) {
      eval::write_episode_video(runs.front().config, 0, video);
    }
    timings.emplace_back("figures and video", since(t));
  }
  timings.emplace_back("total", since(started));
  const fs::path report_path = dir / "report.md";
  write_file_atomically(report_path, report(o, runs, timings, dir));
  std::printf("seegrasp demo: done in %.0f s. Report: %s\n", since(started),
              fs::absolute(report_path).c_str());
#endif
}

void add_demo(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand(
      "demo",
      "The whole pipeline on a small budget: generate a quick dataset, train the quick network, "
      "evaluate it in closed loop beside the sequential and IBVS baselines (static, dynamic, "
      "precision) and write DIR/report.md with the table, figures and a video");
  cmd->add_option("--out", o->out, "Output folder (created)")->required();
  cmd->add_flag("--reuse", o->reuse,
                "Skip the steps whose outputs exist (dataset.h5, model.safetensors, each "
                "eval/<name>.json, episode.mp4); figures are drawn from the evaluations run now");
  cmd->add_option("--pairs", o->pairs, "Expert (image, label) pairs to generate (default 16000)")
      ->check(CLI::Range(100, 100000000));
  cmd->add_option("--epochs", o->epochs, "Training epochs (default 0 = the quick recipe's)")
      ->check(CLI::Range(0, 1000));
  cmd->add_option("--episodes", o->episodes, "Episodes per evaluation (default 40)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", o->seed, "Seed of the dataset and the training (default 0)");
  cmd->add_option("--threads", o->threads, "Threads for every step (default 0 = all cores)")
      ->check(CLI::Range(0, 1024));
  cmd->callback([o] { run_demo(*o); });
}

}  // namespace

SEEGRASP_COMMAND(add_demo)

}  // namespace seegrasp::cli
