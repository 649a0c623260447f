// `seegrasp demo --out DIR`: the whole pipeline in one command, on a laptop-sized budget:
// expert demonstrations (quick preset images) -> the quick network trained on them -> a round of
// on-policy data (DAgger) and retraining -> closed-loop evaluations of the policy beside the sequential and IBVS baselines (static and dynamic, plus
// the precision protocol) -> figures, a video and DIR/report.md (seegrasp::report).
//
// It calls the same library entry points as `seegrasp generate`, `seegrasp train`,
// `seegrasp dagger` and `seegrasp eval` (expert::generate_dataset, train::Trainer,
// dagger::DaggerRun, eval::evaluate), so each step's
// output is what those commands would write. `--reuse` skips the steps whose outputs exist.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "vocabulary.hpp"
#include "whole_number.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/eval/sequential_policy.hpp"
#include "seegrasp/expert/dataset_generation.hpp"
#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/report/demo_report.hpp"
#include "seegrasp/report/episode_video.hpp"
#include "seegrasp/report/figures.hpp"
#if defined(SEEGRASP_HAVE_TRAIN)
#include "seegrasp/train/trainer.hpp"
#endif
#if defined(SEEGRASP_HAVE_DAGGER)
#include "seegrasp/dagger/dagger_run.hpp"
#endif

namespace seegrasp::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct DemoOptions {
  fs::path out;
  bool reuse = false;
  std::uint64_t pairs = 16000;
  int epochs = 0;  // 0: the quick recipe's
  int dagger_rounds = 1;  // 0: the model evaluated is the one trained on the demonstrations
  int episodes = 40;
  double latency = eval::kDefaultLatency;
  std::uint64_t seed = 0;
  int threads = 0;
  // realistic: one camera bracket, the fingers in view, the colour camera and the HSV detector,
  // masses from density x volume (a lab's cell); paper: the camera mount set per object, the
  // exact silhouette, no hand, the uniform masses.
  std::string cell = "realistic";
  bool realistic() const { return cell == "realistic"; }
};

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// 0.095, 0.06: a figure as a person writes it.
std::string short_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

void say(const std::string& text) {
  std::fprintf(stderr, "demo: %s\n", text.c_str());
  std::fflush(stderr);
}

// The cell's episode settings, for every evaluation and the DAgger rollouts: the fingers in view,
// density masses and the colour camera with the HSV detector (realistic), or none of them (paper).
// The camera mount is the model's for the policy (eval::resolve_model_cell).
void apply_cell(const DemoOptions& o, eval::EvalConfig& c) {
  c.latency_s = o.latency;
  if (!o.realistic()) return;
  c.hand_in_view = true;
  c.mass_model = eval::MassModel::Density;
  c.perception.camera = eval::CameraKind::Rgb;
  c.perception.detector.kind = vision::DetectorSpec::Kind::Hsv;
}

// What the DAgger rounds roll out. Trained on the expert's approaches alone, the network never
// saw the states it reaches when it lags behind a moving object or brushes a neighbour, and that
// is where it failed (fingers in the table while chasing a ball at 6 cm/s); the scenarios are the
// evaluation's, on rollout seeds that are never the reporting seed.
constexpr const char* kDemoRollouts = "static,side,clutter,dynamic:0.03,dynamic:0.06";
constexpr int kDemoRolloutsPerRound = 250;

// One evaluation of the demo.
struct Run {
  std::string name;  // file stem: policy_static, ...
  std::string title;
  eval::EvalConfig config;
};

// The baselines as a practitioner would set them for the realistic cell: the settings
// tools/tune_baselines.py chose per scenario on the development seed 500 (never the demo's 1000;
// docs/evaluation.md, "Tuned baselines", gives the sweep and its table).
struct TunedBaselines {
  eval::Scenario scenario;
  double target_speed;  // m/s, dynamic only
  double ibvs_gain_at_zero, ibvs_gain_at_infinity, ibvs_close_tolerance;
  std::optional<eval::ImageCloseTrigger> sequential;  // unset: closes at convergence
};

const std::vector<TunedBaselines>& tuned_baselines() {
  using eval::Scenario;
  static const std::vector<TunedBaselines> tuned = {
      // IBVS gain L0, Linf, close tolerance; sequential: close below this error for N frames.
      {Scenario::StaticTable, 0.0, 5.0, 1.0, 0.08, eval::ImageCloseTrigger{0.1, 1}},
      {Scenario::Dynamic, 0.03, 10.0, 2.0, 0.12, eval::ImageCloseTrigger{0.06, 3}},
      {Scenario::Dynamic, 0.06, 10.0, 2.0, 0.12, eval::ImageCloseTrigger{0.1, 3}},
      {Scenario::Clutter, 0.0, 5.0, 1.0, 0.12, eval::ImageCloseTrigger{0.1, 1}},
  };
  return tuned;
}

std::vector<Run> demo_runs(const fs::path& model, const DemoOptions& o) {
  // Physical grasps (the Franka Hand grasps, lifts and holds) unless stated otherwise.
  auto make = [&](eval::ControllerKind kind, eval::Scenario scenario, bool precision,
                  sim::ObjectShape::Kind object = sim::ObjectShape::Kind::Sphere) {
    eval::EvalConfig c;
    c.objects = {object};
    c.controller = kind;
    c.scenario = scenario;
    c.precision = precision;
    c.model = model;
    c.episodes = o.episodes;
    c.seed = 1000;  // held out: starts differ from the dataset's (eval_config.hpp)
    c.threads = o.threads;
    c.image_size = 96;  // the quick network's input, for the baselines too
    c.target_speed = 0.03;
    apply_cell(o, c);
    if (o.realistic()) {
      // The baselines on the cell's bracket too (the policy takes its model's).
      c.bracket_reach = expert::GeneratorConfig::kCellBracket;
      c.size_classes = expert::GeneratorConfig::kCellSizeClasses;
    }
    return c;
  };
  auto faster = [](eval::EvalConfig c) {
    c.target_speed = 0.06;
    return c;
  };
  using eval::ControllerKind;
  using eval::Scenario;
  std::vector<Run> runs = {
      {"policy_static", "policy, static",
       make(ControllerKind::Policy, Scenario::StaticTable, false)},
      {"sequential_static", "sequential, static",
       make(ControllerKind::Sequential, Scenario::StaticTable, false)},
      {"ibvs_static", "IBVS, static", make(ControllerKind::Ibvs, Scenario::StaticTable, false)},
      {"expert_static", "expert (upper bound), static",
       make(ControllerKind::Expert, Scenario::StaticTable, false)},
      {"policy_side", "policy, side (pedestal)",
       make(ControllerKind::Policy, Scenario::Side, false)},
      {"policy_apple", "policy, static, apple-like body",
       make(ControllerKind::Policy, Scenario::StaticTable, false, sim::ObjectShape::Kind::Apple)},
      {"policy_dynamic", "policy, dynamic 3 cm/s",
       make(ControllerKind::Policy, Scenario::Dynamic, false)},
      {"sequential_dynamic", "sequential, dynamic 3 cm/s",
       make(ControllerKind::Sequential, Scenario::Dynamic, false)},
      {"ibvs_dynamic", "IBVS, dynamic 3 cm/s",
       make(ControllerKind::Ibvs, Scenario::Dynamic, false)},
      {"policy_dynamic_fast", "policy, dynamic 6 cm/s",
       faster(make(ControllerKind::Policy, Scenario::Dynamic, false))},
      {"sequential_dynamic_fast", "sequential, dynamic 6 cm/s",
       faster(make(ControllerKind::Sequential, Scenario::Dynamic, false))},
      {"ibvs_dynamic_fast", "IBVS, dynamic 6 cm/s",
       faster(make(ControllerKind::Ibvs, Scenario::Dynamic, false))},
      {"policy_clutter", "policy, clutter (2-4 solid neighbours)",
       make(ControllerKind::Policy, Scenario::Clutter, false)},
      {"sequential_clutter", "sequential, clutter",
       make(ControllerKind::Sequential, Scenario::Clutter, false)},
      {"ibvs_clutter", "IBVS, clutter", make(ControllerKind::Ibvs, Scenario::Clutter, false)},
      {"policy_precision", "policy, precision protocol",
       make(ControllerKind::Policy, Scenario::StaticTable, true)},
      {"expert_precision", "expert, precision protocol",
       make(ControllerKind::Expert, Scenario::StaticTable, true)},
  };
  if (!o.realistic()) return runs;
  for (const TunedBaselines& t : tuned_baselines()) {
    const std::string where = t.scenario == Scenario::StaticTable ? "static"
                              : t.scenario == Scenario::Clutter   ? "clutter"
                              : t.target_speed > 0.045            ? "dynamic_fast"
                                                                  : "dynamic";
    const std::string title = t.scenario == Scenario::StaticTable ? "static"
                              : t.scenario == Scenario::Clutter   ? "clutter"
                                                                  : "dynamic " +
                                    short_number(100 * t.target_speed) + " cm/s";
    eval::EvalConfig ibvs = make(ControllerKind::Ibvs, t.scenario, false);
    ibvs.target_speed = t.scenario == Scenario::Dynamic ? t.target_speed : ibvs.target_speed;
    ibvs.ibvs.gain_at_zero = t.ibvs_gain_at_zero;
    ibvs.ibvs.gain_at_infinity = t.ibvs_gain_at_infinity;
    ibvs.ibvs.close_tolerance = t.ibvs_close_tolerance;
    runs.push_back({"ibvs_tuned_" + where, "IBVS tuned, " + title, ibvs});
    eval::EvalConfig sequential = make(ControllerKind::Sequential, t.scenario, false);
    sequential.target_speed = ibvs.target_speed;
    sequential.sequential_trigger = t.sequential;
    runs.push_back({"sequential_tuned_" + where, "sequential tuned, " + title, sequential});
  }
  return runs;
}

// Where the steps put their outputs.
struct DemoFiles {
  explicit DemoFiles(const fs::path& dir) : dir(dir) {}
  fs::path dir;
  fs::path dataset = dir / "dataset.h5";
  fs::path demos_model = dir / "model_demos.safetensors";  // trained on dataset.h5 alone
  fs::path dagger = dir / "dagger";                         // seegrasp dagger's run folder
  fs::path model = dir / "model.safetensors";               // the one evaluated
  fs::path evaluations = dir / "eval";
  fs::path figures = dir / "figures";
  fs::path video = dir / "episode.mp4";
  fs::path report = dir / "report.md";
  fs::path evaluation(const Run& run) const { return evaluations / (run.name + ".json"); }
};

// 1. expert demonstrations (seegrasp generate --preset quick)
void generate_step(const DemoOptions& o, const DemoFiles& f) {
  expert::GeneratorConfig g;
  const nn::Architecture quick = nn::Architecture::quick();
  g.image = {.size = quick.input_size, .channels = quick.input_channels()};
  g.world.camera.resolution = quick.input_size;
  if (o.realistic()) {
    g.bracket_reach = expert::GeneratorConfig::kCellBracket;
    g.size_classes = expert::GeneratorConfig::kCellSizeClasses;
    g.world.hand_in_view = true;
  }
  g.validate();
  say("1/5 generating " + std::to_string(o.pairs) + " expert pairs -> " + f.dataset.string());
  Progress progress("generate", o.pairs, "pairs");
  expert::GenerationOptions go;
  go.pairs = o.pairs;
  go.seed = o.seed;
  go.threads = o.threads;
  go.on_progress = [&](const expert::GenerationProgress& p) {
    progress.update(p.pairs, std::to_string(p.demos) + " demos");
  };
  const expert::GenerationStats s = expert::generate_dataset(f.dataset, g, go);
  progress.finish(std::to_string(s.demos) + " demos");
}

#if defined(SEEGRASP_HAVE_TRAIN)
// 2. the quick network (seegrasp train --preset quick)
void train_step(const DemoOptions& o, const DemoFiles& f) {
  train::TrainerConfig c = train::TrainerConfig::for_preset("quick");
  c.dataset = f.dataset;
  c.run_dir = f.dir / "train";
  c.threads = o.threads;
  if (o.epochs > 0) c.epochs = o.epochs;
  // A run folder left by an interrupted demo continues where it stopped.
  c.resume = true;
  say("2/5 training the quick network (" + std::to_string(c.epochs) + " epochs) in " +
      c.run_dir.string());
  train::Trainer trainer(c);
  const train::TrainingSummary s = trainer.run();
  write_file_atomically(f.demos_model, read_file(c.run_dir / "model.safetensors", 4ull << 30));
  char b[128];
  std::snprintf(b, sizeof b, "trained %lld steps, best validation MSE %.5f",
                static_cast<long long>(s.steps), s.best_valid_loss);
  say(b);
}
#endif

#if defined(SEEGRASP_HAVE_DAGGER)

// 3. on-policy data (seegrasp dagger --rounds N): model_demos -> model.safetensors
void dagger_step(const DemoOptions& o, const DemoFiles& f) {
  if (o.dagger_rounds == 0) {
    write_file_atomically(f.model, read_file(f.demos_model, 4ull << 30));
    return;
  }
  dagger::DaggerConfig c;
  c.model = f.demos_model;
  c.dataset = f.dataset;
  c.run_dir = f.dagger;
  c.rounds = o.dagger_rounds;
  c.episodes_per_round = kDemoRolloutsPerRound;
  c.seed = o.seed;
  c.rollouts = dagger::parse_scenario_list(kDemoRollouts, "demo rollouts");
  // A check of each round on the development seed (where the baselines were tuned), not the
  // reporting seed 1000.
  c.evaluation = dagger::parse_scenario_list("dynamic:0.06", "demo evaluation");
  c.eval_episodes = 50;
  c.eval_seed = 500;
  apply_cell(o, c.episode);
  c.threads = o.threads;
  c.resume = true;  // a folder left by an interrupted demo continues where it stopped
  c.validate();
  say("3/5 " + std::to_string(c.rounds) + " DAgger round(s) of " +
      std::to_string(c.episodes_per_round) + " rollouts (" + kDemoRollouts + ") in " +
      f.dagger.string());
  dagger::DaggerRun(c).run();
  const fs::path last = f.dagger / ("round_" + std::to_string(c.rounds)) / "train" /
                        "model.safetensors";
  write_file_atomically(f.model, read_file(last, 4ull << 30));
}
#endif

// 4. the evaluations (seegrasp eval); returns those run now, with their traces.
std::vector<std::pair<std::string, eval::Evaluation>> evaluate_step(const DemoOptions& o,
                                                                    const DemoFiles& f,
                                                                    const std::vector<Run>& runs) {
  std::vector<std::pair<std::string, eval::Evaluation>> fresh;
  int i = 0;
  for (const Run& run : runs) {
    ++i;
    const fs::path json = f.evaluation(run);
    if (o.reuse && fs::exists(json)) {
      say("reusing " + json.string());
      continue;
    }
    say("4/5 evaluation " + std::to_string(i) + "/" + std::to_string(runs.size()) + ": " +
        run.title);
    Progress progress("eval " + run.name, static_cast<std::uint64_t>(run.config.episodes),
                      "episodes");
    eval::EvaluateOptions options;
    options.keep_traces = true;
    options.on_progress = [&](int done, int) { progress.update(static_cast<std::uint64_t>(done)); };
    eval::Evaluation e = eval::evaluate(run.config, options);
    char b[96];
    std::snprintf(b, sizeof b, "%d/%d", e.aggregate.successes, e.aggregate.episodes);
    progress.finish(std::string(b) + (run.config.gripper == sim::WorldConfig::Gripper::Physical ? " lifted" : " grasped"));
    eval::write_json(json, eval::to_json(e));
    fresh.emplace_back(run.name, std::move(e));
  }
  return fresh;
}

// 5. figures of the evaluations run now, and the video (policy, static, episode 0).
void figures_step(const DemoOptions& o, const DemoFiles& f, const std::vector<Run>& runs,
                  const std::vector<std::pair<std::string, eval::Evaluation>>& fresh) {
  say("5/5 figures, video and report");
  auto find = [&](const std::string& name) -> const eval::Evaluation* {
    for (const auto& [n, e] : fresh) {
      if (n == name) return &e;
    }
    return nullptr;
  };
  for (const char* name : {"policy_static", "policy_dynamic", "ibvs_static"}) {
    if (const eval::Evaluation* e = find(name)) {
      report::write_episode_figures(*e, f.figures, std::string(name) + "_");
    }
  }
  const eval::Evaluation* policy = find("policy_static");
  const eval::Evaluation* sequential = find("sequential_static");
  const eval::Evaluation* ibvs = find("ibvs_static");
  if (policy && sequential) {
    std::vector<std::pair<std::string, const eval::Evaluation*>> curves = {
        {"policy", policy}, {"sequential", sequential}};
    if (ibvs) curves.emplace_back("ibvs", ibvs);
    report::write_synergy_figure(curves, f.figures / "synergy.png");
  }
  if (!(o.reuse && fs::exists(f.video)))
    report::write_episode_video(runs.front().config, 0, f.video);
}

// 6. report.md, from every evaluation's JSON in DIR/eval (this run's and reused ones).
void report_step(const DemoOptions& o, const DemoFiles& f, const std::vector<Run>& runs,
                 std::vector<report::StepTime> steps) {
  report::DemoReport r;
  r.command = "seegrasp demo --out " + o.out.string() + (o.realistic() ? "" : " --cell paper");
  r.cell = o.realistic() ? "realistic: one camera bracket " +
                               short_number(expert::GeneratorConfig::kCellBracket) +
                               " m behind the TCP (" + std::to_string(expert::GeneratorConfig::kCellSizeClasses) +
                               " size classes), the fingers in view, the "
                               "colour camera with the HSV detector, masses from density x "
                               "volume, " +
                               short_number(o.latency) + " s latency"
                         : "paper: the camera mount set per object, the exact silhouette, no "
                           "hand in view, " + short_number(o.latency) + " s latency";
  if (o.dagger_rounds > 0) {
    r.model = "the quick network trained on `dataset.h5` (`model_demos.safetensors`), then " +
              std::to_string(o.dagger_rounds) + " DAgger round(s) of " + std::to_string(kDemoRolloutsPerRound) + " rollouts in " +
              kDemoRollouts + " (`dagger/`, `seegrasp dagger`)";
  }
  r.episodes = runs.front().config.episodes;
  r.seed = runs.front().config.seed;
  r.steps = std::move(steps);
  for (const Run& run : runs) {
    const fs::path json = f.evaluation(run);
    if (!fs::exists(json)) continue;
    r.evaluations.push_back({run.name, run.title,
                             eval::aggregate_from_json(read_file(json, 64u << 20), json.string())});
  }
  write_file_atomically(f.report, report::demo_report_markdown(r, f.dir));
}

void run_demo(const DemoOptions& o) {
#if !defined(SEEGRASP_HAVE_TRAIN) || !defined(SEEGRASP_HAVE_DAGGER)
  (void)o;
  throw Error("seegrasp demo needs the train and dagger modules: configure with them in "
              "SEEGRASP_MODULES");
#else
  const auto started = Clock::now();
  const DemoFiles f(o.out);
  fs::create_directories(f.evaluations);
  fs::create_directories(f.figures);
  std::vector<report::StepTime> steps;
  // Runs `step` unless --reuse finds `output`; records its wall time (-1: reused).
  auto timed = [&](const std::string& name, const fs::path& output, auto step) {
    if (o.reuse && fs::exists(output)) {
      say("reusing " + output.string());
      steps.push_back({name, -1});
      return;
    }
    const auto t = Clock::now();
    step();
    steps.push_back({name, since(t)});
  };
  timed("generate dataset.h5", f.dataset, [&] { generate_step(o, f); });
  timed("train model_demos.safetensors", f.demos_model, [&] { train_step(o, f); });
  timed(o.dagger_rounds > 0 ? "DAgger -> model.safetensors" : "model.safetensors", f.model,
        [&] { dagger_step(o, f); });
  const std::vector<Run> runs = demo_runs(f.model, o);
  auto t = Clock::now();
  const auto fresh = evaluate_step(o, f, runs);
  steps.push_back({"evaluate (" + std::to_string(runs.size()) + " runs)", since(t)});
  t = Clock::now();
  figures_step(o, f, runs, fresh);
  steps.push_back({"figures and video", since(t)});
  steps.push_back({"total", since(started)});
  report_step(o, f, runs, std::move(steps));
  std::printf("seegrasp demo: done in %.0f s. Report: %s\n", since(started),
              fs::absolute(f.report).c_str());
#endif
}

}  // namespace

void add_demo_command(CLI::App& app) {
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
  cmd->add_option("--dagger-rounds", o->dagger_rounds,
                  "DAgger rounds after training, each " + std::to_string(kDemoRolloutsPerRound) +
                      " rollouts in " +
                      std::string(kDemoRollouts) +
                      " (0 = evaluate the model trained on the demonstrations alone) " +
                      default_text(o->dagger_rounds))
      ->check(CLI::Range(0, 20));
  cmd->add_option("--episodes", o->episodes, "Episodes per evaluation (default 40)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--latency", o->latency,
                  "Seconds from a camera frame to its command at the 1 kHz stage in every "
                  "evaluation " + default_text(eval::kDefaultLatency))
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--cell", o->cell,
                  "realistic (one camera bracket, the fingers in view, the colour camera with "
                  "the HSV detector, masses from density x volume) or paper (the mount set per "
                  "object, the exact silhouette, no hand, uniform masses) (default realistic)")
      ->check(CLI::IsMember({"realistic", "paper"}));
  cmd->add_option("--seed", o->seed, "Seed of the dataset and the training (default 0)")
      ->check(seed_number());
  cmd->add_option("--threads", o->threads, "Threads for every step (default 0 = all cores)")
      ->check(CLI::Range(0, 1024));
  cmd->callback([o] { run_demo(*o); });
}

}  // namespace seegrasp::cli
