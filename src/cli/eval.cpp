// `seegrasp eval`: closed-loop episodes of a controller on the simulated Panda through the public
// control API (include/seegrasp/eval/, docs/evaluation.md): a summary on stdout, progress on
// stderr, and optionally a JSON report, figures and a video.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "command.hpp"
#include "detector_options.hpp"
#include "number_list.hpp"
#include "vocabulary.hpp"
#include "whole_number.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "stop_request.hpp"
#include "seegrasp/core/comma_list.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/eval/eval_plan.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/report/camera_frames.hpp"
#include "seegrasp/report/episode_video.hpp"
#include "seegrasp/report/figures.hpp"

namespace seegrasp::cli {
namespace {

namespace fs = std::filesystem;

// Defaults come from the configuration structs the options fill.
struct EvalOptions {
  fs::path model;
  int episodes = eval::EvalConfig{}.episodes;
  std::uint64_t seed = eval::EvalConfig{}.seed;
  std::string scenario{eval::scenario_name(eval::EvalConfig{}.scenario)};
  std::string controller = "policy";
  double fov = 0.0;  // 0: the model's (policy) or 70
  std::string tilt = "0";
  std::string target_speed = std::to_string(eval::EvalConfig{}.target_speed);
  std::string motion{eval::motion_name(eval::EvalConfig{}.motion)};
  std::string ball_radius;
  std::string objects = "sphere";
  std::string gripper = "physical";
  double grasp_force = eval::GraspProgram{}.grasp_force;
  std::optional<double> collision_reflex = eval::GraspProgram{}.collision_reflex_force;
  std::string mass{eval::mass_model_name(eval::EvalConfig{}.mass_model)};
  bool sequential_open = false;
  bool ibvs_close_on_converge = false;
  std::string ibvs_gain;  // "L0,LINF"; empty: IbvsConfig's
  double ibvs_close_tolerance = eval::IbvsConfig{}.close_tolerance;
  double sequential_close_error = 0.0;  // 0: at convergence
  double bracket = -1.0;  // < 0: the model's (eval::EvalConfig::bracket_reach unset)
  int size_classes = eval::EvalConfig{}.size_classes;
  int sequential_steady_ticks = eval::ImageCloseTrigger{}.steady_ticks;
  bool precision = false;
  bool hand_in_view = false;
  bool align_fingers = false;
  bool turn_hand = false;
  bool feed_forward = eval::EvalConfig{}.expert_feed_forward;
  double funnel = eval::EvalConfig{}.funnel_slope;
  fs::path json, plots, episode_video;
  int threads = eval::EvalConfig{}.threads;
  double max_time = 0.0;  // 0: the default for the mode (eval::default_max_time_s)
  double latency = eval::EvalConfig{}.latency_s;
  int image_size = 0;
  int camera_resolution = 0;
  std::string head_precision = "f32";
  // Perception (docs/perception.md).
  std::string camera = "exact";
  std::string detector;  // empty: exact for the exact camera, hsv for rgb
  std::string detection_noise;
  std::string noise_scale = "1";
  std::string distractors = "0";
  bool vary_lighting = false, vary_sensor = false;
  vision_dnn::OnnxDetectorConfig onnx;  // --detector-input, -score, -nms, -class
  fs::path camera_frames;
};

// Which options were given (rules about options that only apply to some scenarios).
struct Given {
  bool target_speed = false;
  bool tilt = false;
  // The options whose count() tells the above.
  struct Options {
    CLI::Option* target_speed = nullptr;
    CLI::Option* tilt = nullptr;
  };
};

// "N" or "MIN,MAX" distractors.
std::pair<int, int> parse_distractors(const std::string& text) {
  const std::vector<double> v = parse_number_list(text, "--distractors");
  const auto whole = [&](double x) {
    if (!(x >= 0 && x <= 8 && x == std::floor(x))) {
      throw ConfigError("--distractors = \"" + text +
                        "\": expected N or MIN,MAX, whole numbers in [0, 8]");
    }
    return static_cast<int>(x);
  };
  if (v.size() == 1) return {whole(v[0]), whole(v[0])};
  if (v.size() == 2 && v[0] <= v[1]) return {whole(v[0]), whole(v[1])};
  throw ConfigError("--distractors = \"" + text + "\": expected N or MIN,MAX with MIN <= MAX");
}

eval::PerceptionConfig perception_from(const EvalOptions& o) {
  eval::PerceptionConfig p;
  p.camera = eval::parse_camera(o.camera, "--camera");
  p.detector = vision::parse_detector_spec(
      !o.detector.empty() ? std::string_view(o.detector) : eval::default_detector(p.camera),
      "--detector");
  p.onnx = o.onnx;
  p.noise = vision::parse_detection_noise(o.detection_noise, "--detection-noise");
  const auto [lo, hi] = parse_distractors(o.distractors);
  p.appearance.distractors_min = lo;
  p.appearance.distractors_max = hi;
  p.appearance.vary_lighting = o.vary_lighting;
  p.appearance.vary_sensor = o.vary_sensor;
  return p;
}

std::string summary(const eval::Evaluation& e) {
  const eval::Aggregate& a = e.aggregate;
  char out[1024];
  std::string outcomes;
  for (const auto& [name, count] : a.outcomes) {
    outcomes += (outcomes.empty() ? "" : ", ") + name + " " + std::to_string(count);
  }
  std::string physical;
  if (a.physical) {
    char line[512];
    std::snprintf(line, sizeof line,
                  "  physical: lifted %.1f%%   knocked %.1f%%   time to lift %.2f s (p10 %.2f, "
                  "p90 %.2f)   push before the grasp %.2f mm (p90 %.2f)   pad force %.1f N\n"
                  "  contact before the grasp: %.1f N median, %.1f N p90, %.1f N max\n",
                  100.0 * a.lift_success_rate, 100.0 * a.knocked_rate, a.time_to_lift_s_median,
                  a.time_to_lift_s_p10, a.time_to_lift_s_p90,
                  a.displacement_before_grasp_mm_median, a.displacement_before_grasp_mm_p90,
                  a.grasp_force_n_median, a.contact_force_before_grasp_n_median,
                  a.contact_force_before_grasp_n_p90, a.contact_force_before_grasp_n_max);
    physical = line;
    if (std::isfinite(a.neighbour_disturbed_rate)) {
      std::snprintf(line, sizeof line,
                    "  clutter: a neighbour disturbed (moved > %.0f mm) in %.1f%% of the episodes\n",
                    1e3 * e.config.clutter.disturbed_distance, 100.0 * a.neighbour_disturbed_rate);
      physical += line;
    }
    std::string by_size;
    for (const eval::Aggregate::PerSize& b : a.per_size) {
      std::snprintf(line, sizeof line, "%s%.1f-%.1f mm %d/%d", by_size.empty() ? "" : ", ",
                    1e3 * b.size_min, 1e3 * b.size_max, b.successes, b.episodes);
      by_size += line;
    }
    if (a.per_size.size() > 1) physical += "  lifted by object size: " + by_size + "\n";
    if (std::isfinite(a.yaw_rate_abs_at_target_median)) {
      std::snprintf(line, sizeof line,
                    "  at the target the yaw rate |yaw| median %.3f rad/s (p90 %.3f)\n",
                    a.yaw_rate_abs_at_target_median, a.yaw_rate_abs_at_target_p90);
      physical += line;
    }
    for (const eval::Aggregate::PerObject& po : a.per_object) {
      std::snprintf(line, sizeof line, "    %-8s %d/%d lifted\n", po.shape.c_str(),
                    po.successes, po.episodes);
      physical += line;
    }
  }
  std::snprintf(
      out, sizeof out,
      "  success %d/%d (%.1f%%)   final error median %.2f mm (p90 %.2f)   time to converge "
      "%.2f s, to grasp %.2f s (medians)\n"
      "  at the target (%d of %d; the others are failures): gamma median %.2f mm/s (p90 %.2f, "
      "mean %.2f)   |e_w| median %.4f (p90 %.4f)   grasp distance %.1f mm\n"
      "  synergy: rank correlation with distance %+.2f per episode (pooled %+.2f), max far "
      "(> 2 cm) %.2f, mean near %.2f\n"
      "  1 kHz command peaks: accel %.2f m/s^2, jerk %.1f m/s^3; arm (25 Hz) median peaks "
      "%.2f m/s^2, %.1f m/s^3; path %.3f m\n"
      "  outcomes: %s\n%s",
      a.successes, a.episodes, 100.0 * a.success_rate, a.final_error_mm_median,
      a.final_error_mm_p90, a.time_to_converge_s_median, a.time_to_grasp_s_median, a.at_target,
      a.at_target + a.not_at_target, 1e3 * a.gamma_at_target_median, 1e3 * a.gamma_at_target_p90,
      1e3 * a.gamma_at_target_mean, a.ew_abs_at_target_median, a.ew_abs_at_target_p90,
      a.grasp_distance_mm_mean, a.synergy_rank_correlation_mean,
      a.synergy_rank_correlation_pooled, a.synergy_max_far, a.synergy_mean_near,
      a.peak_accel_command_max, a.peak_jerk_command_max, a.peak_accel_arm_median,
      a.peak_jerk_arm_median, a.path_length_m_mean, outcomes.c_str(), physical.c_str());
  return out;
}

std::vector<eval::ControllerKind> controllers_from(const std::string& list) {
  std::vector<eval::ControllerKind> out;
  for (const std::string_view name : comma_list(list)) {
    out.push_back(eval::parse_controller(name, "--controller"));
  }
  return out;
}

// The options as the library's request; the rules of combining them are the library's
// (EvalConfig::validate, eval::plan_evaluation), those about options given are here.
eval::EvalRequest request_from(const EvalOptions& o, const Given& given) {
  eval::EvalRequest r;
  eval::EvalConfig& c = r.base;
  c.scenario = eval::parse_scenario(o.scenario, "--scenario");
  r.controllers = controllers_from(o.controller);
  c.controller = r.controllers.front();
  c.perception = perception_from(o);
  c.model = o.model;
  c.episodes = o.episodes;
  c.seed = o.seed;
  c.fov_deg = o.fov;
  c.motion = eval::parse_motion(o.motion, "--motion");
  c.precision = o.precision;
  c.align_fingers = o.align_fingers;
  c.turn_hand = o.turn_hand;
  c.expert_feed_forward = o.feed_forward;
  c.funnel_slope = o.funnel;
  c.threads = o.threads;
  c.latency_s = o.latency;
  c.image_size = o.image_size;
  c.camera_resolution = o.camera_resolution;
  c.gripper = sim::parse_gripper(o.gripper, "--gripper");
  c.objects = sim::parse_shape_list(o.objects, "--objects");
  c.program.grasp_force = o.grasp_force;
  c.program.collision_reflex_force = o.collision_reflex;
  c.mass_model = eval::parse_mass_model(o.mass, "--mass");
  c.sequential_open = o.sequential_open;
  c.ibvs_close_on_converge = o.ibvs_close_on_converge;
  if (o.bracket >= 0) c.bracket_reach = o.bracket;
  c.size_classes = o.size_classes;
  c.hand_in_view = o.hand_in_view;
  c.ibvs.close_tolerance = o.ibvs_close_tolerance;
  if (!o.ibvs_gain.empty()) {
    const std::vector<double> gain = parse_number_list(o.ibvs_gain, "--ibvs-gain");
    if (gain.size() != 2) {
      throw ConfigError("--ibvs-gain = \"" + o.ibvs_gain +
                        "\": expected L0,LINF in 1/s, the gain at zero error and far away");
    }
    c.ibvs.gain_at_zero = gain[0];
    c.ibvs.gain_at_infinity = gain[1];
  }
  if (o.sequential_close_error > 0) {
    c.sequential_trigger = eval::ImageCloseTrigger{.close_error = o.sequential_close_error,
                                                   .steady_ticks = o.sequential_steady_ticks};
  }
  c.limits.head_precision = nn::parse_head_precision(o.head_precision, "--head-precision");
  if (o.max_time > 0) c.max_time_s = o.max_time;
  if (!o.ball_radius.empty()) {
    const std::vector<double> radius = parse_number_list(o.ball_radius, "--ball-radius");
    if (radius.size() != 2) {
      throw ConfigError("--ball-radius = \"" + o.ball_radius +
                        "\": expected MIN,MAX in metres, e.g. 0.025,0.035");
    }
    c.ball_radius_min = radius[0];
    c.ball_radius_max = radius[1];
  }
  r.tilt_deg = parse_number_list(o.tilt, "--tilt");
  r.target_speed = parse_number_list(o.target_speed, "--target-speed");
  r.noise_scale = parse_number_list(o.noise_scale, "--noise-scale");
  if (given.target_speed && c.scenario != eval::Scenario::Dynamic) {
    throw ConfigError("--target-speed applies to --scenario dynamic only (the scenario is " +
                      o.scenario + ")");
  }
  if (given.tilt && c.scenario == eval::Scenario::Side) {
    throw ConfigError("--tilt applies to the table scenarios (static, dynamic, clutter): in the "
                      "side scenario the ball is held in the air");
  }
  return r;
}

// Fails before any work if an output could not be written at the end.
void check_outputs(const EvalOptions& o, const eval::EvalConfig& base) {
  if (!o.episode_video.empty() && o.episode_video.extension() != ".mp4") {
    throw ConfigError("--episode-video = " + o.episode_video.string() +
                      ": expected a file name ending in .mp4");
  }
  if (!o.json.empty() && o.json != "-") check_output_path(o.json, "--json");
  if (!o.episode_video.empty()) check_output_path(o.episode_video, "--episode-video");
  if (!o.camera_frames.empty() && base.perception.camera != eval::CameraKind::Rgb) {
    throw ConfigError("--camera-frames writes the colour camera's frames: add --camera rgb");
  }
}

// Every point of the plan, with a progress line each; results[controller][point].
std::vector<std::vector<eval::Evaluation>> run_plan(const eval::EvalPlan& plan, bool keep_traces) {
  std::vector<std::vector<eval::Evaluation>> results(plan.controllers.size());
  for (std::size_t k = 0; k < plan.controllers.size(); ++k) {
    for (const eval::EvalConfig& c : plan.points[k]) {
      std::string label = "eval " + std::string(eval::controller_name(c.controller)) + "/" +
                          std::string(eval::scenario_name(c.scenario));
      if (plan.sweep()) {
        char b[64];
        std::snprintf(b, sizeof b, " %s %g", plan.sweep_parameter.c_str(),
                      eval::sweep_value(c, plan.sweep_parameter));
        label += b;
      }
      Progress progress(label, static_cast<std::uint64_t>(c.episodes), "episodes");
      eval::EvaluateOptions options;
      options.keep_traces = keep_traces;
      options.on_progress = [&](int done, int) {
        progress.update(static_cast<std::uint64_t>(done));
      };
      options.cancel = &stop_requested();  // set by an embedding program (stop_request.hpp)
      results[k].push_back(eval::evaluate(c, options));
      if (results[k].back().cancelled) throw_interrupted("eval: interrupted, nothing written");
      progress.finish();
    }
  }
  return results;
}

void print_summary(const eval::Evaluation& e) {
  const eval::EvalConfig& c = e.config;
  std::printf("seegrasp eval: %s on %s%s, %d episodes (seed %llu), fov %.0f deg",
              std::string(eval::controller_name(c.controller)).c_str(),
              std::string(eval::scenario_name(c.scenario)).c_str(),
              c.precision ? " (precision protocol)" : "", c.episodes,
              static_cast<unsigned long long>(c.seed), c.fov_deg);
  if (c.tilt_deg > 0) std::printf(", tilt %.0f deg", c.tilt_deg);
  if (c.scenario == eval::Scenario::Dynamic) {
    std::printf(", ball %s at %.3f m/s", std::string(eval::motion_name(c.motion)).c_str(),
                c.target_speed);
  }
  if (c.perception.camera != eval::CameraKind::Exact ||
      c.perception.detector.kind != vision::DetectorSpec::Kind::Exact ||
      vision::scaled(c.perception.noise, c.perception.noise_scale).any()) {
    std::printf(", %s", c.perception.describe().c_str());
  }
  std::printf(", %.1f s wall\n%s", e.wall_s, summary(e).c_str());
}

void write_figures(const fs::path& folder, const eval::EvalPlan& plan,
                   const std::vector<std::vector<eval::Evaluation>>& results) {
  std::vector<fs::path> files;
  std::vector<std::pair<std::string, const eval::Evaluation*>> runs;
  std::vector<std::pair<std::string, std::vector<const eval::Evaluation*>>> sweeps;
  for (std::size_t k = 0; k < plan.controllers.size(); ++k) {
    const std::string name(eval::controller_name(plan.controllers[k]));
    std::vector<const eval::Evaluation*> series;
    for (std::size_t i = 0; i < results[k].size(); ++i) {
      std::string prefix = plan.controllers.size() > 1 ? name + "_" : "";
      if (plan.sweep()) prefix += "point" + std::to_string(i) + "_";
      auto f = report::write_episode_figures(results[k][i], folder, prefix);
      files.insert(files.end(), f.begin(), f.end());
      series.push_back(&results[k][i]);
    }
    runs.emplace_back(name, &results[k].front());
    sweeps.emplace_back(name, series);
  }
  auto f = report::write_synergy_figure(runs, folder / "synergy.png");
  files.insert(files.end(), f.begin(), f.end());
  if (plan.sweep()) {
    auto g = report::write_sweep_figure(sweeps, plan.sweep_parameter,
                                        folder / ("success_vs_" + plan.sweep_parameter + ".png"));
    files.insert(files.end(), g.begin(), g.end());
  }
  std::printf("figures: %zu files in %s\n", files.size(), folder.c_str());
}

// One controller: its report; several: each controller's report as it would be alone.
std::string json_report(const eval::EvalPlan& plan,
                        const std::vector<std::vector<eval::Evaluation>>& results) {
  const auto one = [&](std::size_t k) {
    return plan.sweep() ? eval::sweep_to_json(results[k], plan.sweep_parameter)
                        : eval::to_json(results[k].front());
  };
  if (plan.controllers.size() == 1) return one(0);
  nlohmann::json j = {{"format", "seegrasp-eval-comparison"},
                      {"version", 1},
                      {"runs", nlohmann::json::array()}};
  for (std::size_t k = 0; k < plan.controllers.size(); ++k) {
    j["runs"].push_back({{"controller", std::string(eval::controller_name(plan.controllers[k]))},
                         {"report", nlohmann::json::parse(one(k))}});
  }
  return j.dump(2) + "\n";
}

void run_eval(const EvalOptions& o, const Given& given) {
  const eval::EvalRequest request = request_from(o, given);
  check_outputs(o, request.base);
  const eval::EvalPlan plan = eval::plan_evaluation(request);
  const auto results = run_plan(plan, !o.plots.empty());
  for (const auto& per_controller : results) {
    for (const eval::Evaluation& e : per_controller) print_summary(e);
  }
  if (!o.plots.empty()) write_figures(o.plots, plan, results);
  const eval::EvalConfig& first = plan.points.front().front();
  if (!o.episode_video.empty()) {
    const eval::EpisodeResult r = report::write_episode_video(first, 0, o.episode_video);
    std::printf("video: %s (episode 0, %zu frames, %s)\n", o.episode_video.c_str(),
                r.ticks.size(), eval::to_string(r.outcome));
  }
  if (!o.camera_frames.empty()) {
    const std::size_t n = report::write_camera_frames(first, 0, o.camera_frames);
    std::printf("camera frames: %zu PNGs of episode 0 in %s\n", n, o.camera_frames.c_str());
  }
  if (!o.json.empty()) write_json_output(o.json, json_report(plan, results));
}

}  // namespace

namespace {

void add_episode_options(CLI::App* cmd, EvalOptions* o, const eval::EvalConfig& defaults) {
  cmd->add_option("--episodes", o->episodes, "Episodes " + default_text(defaults.episodes))
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--seed", o->seed,
                  "Evaluation seed; its start poses never coincide with `seegrasp generate "
                  "--seed` of the same number " + default_text(defaults.seed))
      ->check(seed_number());
  cmd->add_option("--scenario", o->scenario,
                  "static (up-down grasp, ball on the table), side (camera looking horizontally "
                  "at a ball in the air), dynamic (ball moving on the table) or clutter (static "
                  "with 2-4 rigid neighbours 6-12 cm away, that the fingers can push; the colour "
                  "camera draws them) " +
                      default_text(o->scenario));
  cmd->add_option("--controller", o->controller,
                  "policy (the trained network), expert (ground-truth field, an upper bound), "
                  "sequential (expert motion, gripper pre-shaped to the object's width + 10 mm, "
                  "closing after it stops), ibvs (classic IBVS with known intrinsics and object "
                  "size, pre-shaped, closing once its feature error is small); or a "
                  "comma-separated list to compare them on the same episodes (policy,ibvs) " +
                      default_text(o->controller));
}

void add_grasp_options(CLI::App* cmd, EvalOptions* o) {
  cmd->add_option("--gripper", o->gripper,
                  "physical (the Franka Hand in Bullet grasps with force, lifts 10 cm at 5 cm/s "
                  "and holds 2 s; success = lifted) or virtual (the paper's geometric success at "
                  "convergence, no contacts) " + default_text(o->gripper));
  cmd->add_option("--objects", o->objects,
                  "Object shape: sphere (what the policy is trained on), apple, cylinder, box, "
                  "lying-cylinder (a can on its side), or mix (sphere, apple, cylinder and box, "
                  "drawn per episode, reported per shape) " +
                      default_text(o->objects));
  cmd->add_option("--grasp-force", o->grasp_force,
                  "Physical grasp: each pad's squeeze, N (the Franka Hand's continuous maximum is "
                  "70) " + default_text(o->grasp_force))
      ->check(CLI::Range(0.1, 70.0));
  cmd->add_option("--collision-reflex", o->collision_reflex,
                  "Physical grasp: stop the arm when a pad or the hand pushes the object harder "
                  "than N newtons before the grasp (outcome 'collision reflex'; libfranka's "
                  "examples use 20) (default: no reflex)")
      ->check(CLI::Range(0.1, 1000.0));
  const eval::EvalConfig defaults;
  char uniform[64];
  std::snprintf(uniform, sizeof uniform, "%g-%g kg", defaults.mass_min, defaults.mass_max);
  cmd->add_option("--mass", o->mass,
                  "Physical grasp: the object's mass, uniform (" + std::string(uniform) +
                      " whatever its size) or density (each shape's typical density times its "
                      "volume: docs/simulation.md) " + default_text(o->mass));
  cmd->add_flag("--hand-in-view", o->hand_in_view,
                "The fingers in the camera's view: drawn by the colour camera, taken out of the "
                "exact silhouette where they hide the object (default off)");
  cmd->add_flag("--sequential-open", o->sequential_open,
                "Sequential baseline with the gripper fully open until it stops (paper Fig. 11's "
                "traditional method) instead of pre-shaped");
  cmd->add_flag("--ibvs-close-on-converge", o->ibvs_close_on_converge,
                "IBVS baseline with the gripper fully open until it stops instead of pre-shaped "
                "and closing inside its feature-error tolerance");
  char gain[64];
  std::snprintf(gain, sizeof gain, "%g,%g", defaults.ibvs.gain_at_zero,
                defaults.ibvs.gain_at_infinity);
  cmd->add_option("--ibvs-gain", o->ibvs_gain,
                  "IBVS's adaptive gain L0,LINF in 1/s: at zero feature error and far away "
                  "(default " + std::string(gain) + ")");
  cmd->add_option("--ibvs-close-tolerance", o->ibvs_close_tolerance,
                  "IBVS closes the pre-shaped hand once its normalised feature error is below "
                  "this " + default_text(o->ibvs_close_tolerance))
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--bracket", o->bracket,
                  "Camera mount for every episode, m behind the TCP, each object given its size "
                  "class's target; 0 = set per object to its stopping distance (default: the "
                  "policy's model's mount, per object for the baselines)")
      ->check(CLI::Range(0.0, 0.3));
  cmd->add_option("--size-classes", o->size_classes,
                  "With --bracket: the size range in this many classes " +
                      default_text(o->size_classes))
      ->check(CLI::Range(1, 100));
  cmd->add_option("--sequential-close-error", o->sequential_close_error,
                  "Sequential closes once the disc's normalised feature error has stayed below "
                  "this for --sequential-steady-ticks frames, while the arm may still move; 0 = "
                  "when it converges (default 0)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--sequential-steady-ticks", o->sequential_steady_ticks,
                  "Frames in a row for --sequential-close-error " +
                      default_text(o->sequential_steady_ticks))
      ->check(CLI::Range(1, 1000));
}

// The scene and what is swept in it; returns the options whose presence a rule checks.
Given::Options add_scene_options(CLI::App* cmd, EvalOptions* o, const eval::EvalConfig& defaults) {
  cmd->add_option("--fov", o->fov,
                  "Camera field of view, deg (default: the FOV the policy's model was trained "
                  "with, 70 for the baselines; the paper also evaluates 135)")
      ->check(CLI::Range(0.0, 179.999));
  Given::Options given;
  given.tilt = cmd->add_option(
      "--tilt", o->tilt,
      "Table tilt under the ball, deg in [0, 80), or a comma-separated list to sweep; the camera "
      "keeps its up-down approach (docs/evaluation.md) " + default_text(o->tilt));
  given.target_speed = cmd->add_option(
      "--target-speed", o->target_speed,
      "Ball speed in the dynamic scenario, m/s, or a comma-separated list to sweep " +
          default_text(defaults.target_speed));
  cmd->add_option("--motion", o->motion,
                  "Ball motion in the dynamic scenario: line, circle (radius 5 cm) or mixed "
                  "(alternating) " + default_text(o->motion));
  cmd->add_option("--ball-radius", o->ball_radius,
                  "Object size range MIN,MAX in m: the ball's radius, the size the other shapes "
                  "are scaled by (the widest object must fit the Franka Hand's 80 mm with 5 mm to "
                  "spare on each side) (default " + std::to_string(defaults.ball_radius_min) +
                      "," + std::to_string(defaults.ball_radius_max) + ", the training range)");
  cmd->add_flag("--turn-hand", o->turn_hand,
                "The expert turns the hand about the optical axis while approaching so the "
                "fingers close along the object's grasp axis (a box across its narrower side; a "
                "round object in clutter along the line clearest of its neighbours), at a yaw "
                "rate read from that axis's angle in the image; a policy whose model has a yaw "
                "output always turns (on by itself), one without is refused (default off)");
  cmd->add_flag("--align-fingers", o->align_fingers,
                "On a tilted table: turn the hand about its approach axis at the start so the "
                "fingers close along the slope's level line (a grasp-planning choice; the iconic "
                "input and the camera-frame output turn with it)");
  return given;
}

void add_expert_options(CLI::App* cmd, EvalOptions* o, const eval::EvalConfig& defaults) {
  cmd->add_option("--funnel", o->funnel,
                  "Expert and sequential: the expert field's funnel slope (0: the straight "
                  "approach; match the policy's data; docs/expert.md) " +
                      default_text(defaults.funnel_slope))
      ->check(CLI::NonNegativeNumber);
  add_on_off(cmd, "--feed-forward", o->feed_forward,
             "Expert and sequential: add the ball's velocity to the field's command (the expert "
             "seegrasp dagger labels moving states with) (default off: the field alone)");
  cmd->add_flag("--precision", o->precision,
                "Paper 5.5's protocol: stop threshold 0, run to standstill, report gamma and "
                "e_w at the end");
}

void add_output_options(CLI::App* cmd, EvalOptions* o) {
  cmd->add_option("--json", o->json,
                  "Write the report (aggregate and per-episode rows) to FILE, atomically; - "
                  "prints it");
  cmd->add_option("--plots", o->plots,
                  "Write figures (PNG) and their series (CSV) into this folder (created)");
  cmd->add_option("--episode-video", o->episode_video,
                  "Write an MP4 of episode 0 (external view, camera view, iconic input, command)");
}

void add_run_options(CLI::App* cmd, EvalOptions* o, const eval::EvalConfig& defaults) {
  cmd->add_option("--threads", o->threads,
                  "Episodes in parallel, each with its own simulator and controller; results do "
                  "not depend on it (default 0 = all cores)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--max-time", o->max_time,
                  "Simulated seconds for the approach; the physical grasp, lift and hold come "
                  "after it (default " +
                      std::to_string(static_cast<int>(
                          eval::default_max_time_s(eval::Scenario::StaticTable, false))) +
                      "; dynamic " +
                      std::to_string(static_cast<int>(
                          eval::default_max_time_s(eval::Scenario::Dynamic, false))) +
                      "; precision " +
                      std::to_string(static_cast<int>(
                          eval::default_max_time_s(eval::Scenario::StaticTable, true))) +
                      ")")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--latency", o->latency,
                  "Seconds from a camera frame to its command at the 1 kHz stage " +
                      default_text(defaults.latency_s))
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--image-size", o->image_size,
                  "Camera and iconic image side for the baselines, px (default 96; the policy "
                  "uses its model's input)")
      ->check(CLI::Range(8, 4096));
  cmd->add_option("--camera-resolution", o->camera_resolution,
                  "The camera's image side, px (default: the iconic input's, 96 for the quick "
                  "model); detections are cropped and scaled to the input, and noise lengths in px "
                  "are the camera's")
      ->check(CLI::Range(8, 4096));
  cmd->add_option("--head-precision", o->head_precision,
                  "How the policy's inference session stores the network head: f32, bf16 or int8 "
                  "(faster ticks; the accuracy cost is in docs/network.md) " +
                      default_text(o->head_precision))
      ->check(CLI::IsMember({"f32", "bf16", "int8"}));
}

void add_perception_options(CLI::App* cmd, EvalOptions* o) {
  // Perception (docs/perception.md).
  cmd->add_option("--camera", o->camera,
                  "exact (the object's exact silhouette) or rgb (the colour camera: textured "
                  "table, lit object, shadows, sensor noise) " + default_text(o->camera));
  cmd->add_option("--detector", o->detector,
                  "exact (the silhouette), hsv (in simulation: the rendered object's range), "
                  "hsv:H1,H2,S,V or onnx:PATH (a YOLOv5/v8 model) (default exact, hsv with "
                  "--camera rgb)");
  cmd->add_option("--detection-noise", o->detection_noise,
                  "Noise on every controller's detection: comma-separated NAME=VALUE of "
                  "centre_jitter_px, size_bias, size_jitter, jitter_probability, "
                  "occlusion_probability, occlusion_max_fraction, box_probability, "
                  "box_edge_jitter_px, dropout_rate, false_detection_rate, false_radius_min, "
                  "false_radius_max, latency_frames, or a base none|training (default none)");
  cmd->add_option("--noise-scale", o->noise_scale,
                  "Multiply the detection noise's magnitudes and rates by this, or sweep a "
                  "comma-separated list " + default_text(o->noise_scale));
  cmd->add_option("--distractors", o->distractors,
                  "Distractor objects around the target, N or MIN,MAX per episode (--camera rgb) " +
                      default_text(o->distractors));
  cmd->add_flag("--vary-lighting", o->vary_lighting,
                "Light direction, strength and exposure drawn per episode (--camera rgb)");
  cmd->add_flag("--vary-sensor", o->vary_sensor,
                "Sensor noise, blur and motion blur drawn per episode (--camera rgb)");
  add_onnx_detector_options(cmd, o->onnx);
  cmd->add_option("--camera-frames", o->camera_frames,
                  "Write episode 0's colour camera frames (every 5th tick) beside the exact "
                  "silhouette and the controller's input, as PNGs into this folder (created)");
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  const eval::EvalConfig defaults;
  auto* cmd = app.add_subcommand(
      "eval",
      "Closed-loop evaluation on the simulated Panda through the public controller API (25 Hz "
      "controller, 1 kHz command filter), from random start poses on the rings with held-out "
      "seeds (docs/evaluation.md)");
  cmd->add_option("--model", o->model, "Model file (seegrasp train's model.safetensors); "
                                       "required for --controller policy")
      ->check(CLI::ExistingFile);
  add_episode_options(cmd, o.get(), defaults);
  add_grasp_options(cmd, o.get());
  const Given::Options given = add_scene_options(cmd, o.get(), defaults);
  add_expert_options(cmd, o.get(), defaults);
  add_output_options(cmd, o.get());
  add_run_options(cmd, o.get(), defaults);
  add_perception_options(cmd, o.get());
  auto retired = std::make_shared<RetiredOptions>(cmd);
  retired->add("--video", "use --episode-video FILE.mp4 (--video names an input video elsewhere)");
  retired->add("--object", "use --objects SHAPES (as seegrasp generate)");
  cmd->callback([o, given, retired] {
    retired->refuse_given();
    run_eval(*o, Given{.target_speed = given.target_speed->count() > 0,
                       .tilt = given.tilt->count() > 0});
  });
}

}  // namespace seegrasp::cli
