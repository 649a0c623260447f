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
#include "whole_number.hpp"
#include "detector_options.hpp"
#include "number_list.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "stop_request.hpp"
#include "seegrasp/core/comma_list.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/report/camera_frames.hpp"
#include "seegrasp/report/episode_video.hpp"
#include "seegrasp/report/figures.hpp"

namespace seegrasp::cli {
namespace {

namespace fs = std::filesystem;

struct EvalOptions {
  fs::path model;
  int episodes = 20;
  std::uint64_t seed = 1;
  std::string scenario = "static";
  std::string controller = "policy";
  double fov = 0.0;  // 0: the model's (policy) or 70
  std::string tilt = "0";
  std::string target_speed = "0.03";
  std::string motion = "mixed";
  std::string ball_radius;
  std::string object = "sphere";
  std::string gripper = "physical";
  double grasp_force = 20.0;
  bool sequential_open = false;
  bool ibvs_close_on_converge = false;
  bool precision = false;
  bool align_fingers = false;
  bool feed_forward = false;
  double funnel = expert::ExpertFieldConfig{}.funnel_slope;
  fs::path json, plots, video;
  int threads = 0;
  double max_time = 0.0;  // 0: the default for the mode
  double latency = 0.0;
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
      !o.detector.empty() ? o.detector : (p.camera == eval::CameraKind::Rgb ? "hsv" : "exact"),
      "--detector");
  p.onnx = o.onnx;
  p.noise = vision::parse_detection_noise(o.detection_noise, "--detection-noise");
  const auto [lo, hi] = parse_distractors(o.distractors);
  p.appearance.distractors_min = lo;
  p.appearance.distractors_max = hi;
  p.appearance.vary_lighting = o.vary_lighting;
  p.appearance.vary_sensor = o.vary_sensor;
  const bool rgb_only = lo > 0 || hi > 0 || o.vary_lighting || o.vary_sensor;
  if (rgb_only && p.camera != eval::CameraKind::Rgb) {
    throw ConfigError("--distractors, --vary-lighting and --vary-sensor change the colour "
                      "camera's scene: add --camera rgb");
  }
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
                  "p90 %.2f)   push before the grasp %.2f mm (p90 %.2f)   pad force %.1f N\n",
                  100.0 * a.lift_success_rate, 100.0 * a.knocked_rate, a.time_to_lift_s_median,
                  a.time_to_lift_s_p10, a.time_to_lift_s_p90,
                  a.displacement_before_grasp_mm_median, a.displacement_before_grasp_mm_p90,
                  a.grasp_force_n_median);
    physical = line;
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
      "  gamma mean %.4f m/s   e_w mean %+.4f (|e_w| %.4f)   grasp distance %.1f mm\n"
      "  synergy: rank correlation with distance %+.2f per episode (pooled %+.2f), max far "
      "(> 2 cm) %.2f, mean near %.2f\n"
      "  1 kHz command peaks: accel %.2f m/s^2, jerk %.1f m/s^3; arm (25 Hz) median peaks "
      "%.2f m/s^2, %.1f m/s^3; path %.3f m\n"
      "  outcomes: %s\n%s",
      a.successes, a.episodes, 100.0 * a.success_rate, a.final_error_mm_median,
      a.final_error_mm_p90, a.time_to_converge_s_median, a.time_to_grasp_s_median, a.gamma_mean,
      a.ew_mean, a.ew_abs_mean, a.grasp_distance_mm_mean, a.synergy_rank_correlation_mean,
      a.synergy_rank_correlation_pooled, a.synergy_max_far, a.synergy_mean_near,
      a.peak_accel_command_max, a.peak_jerk_command_max, a.peak_accel_arm_median,
      a.peak_jerk_arm_median, a.path_length_m_mean, outcomes.c_str(), physical.c_str());
  return out;
}

void run_eval(const EvalOptions& o, bool speed_given, bool tilt_given) {
  eval::EvalConfig base;
  base.scenario = eval::parse_scenario(o.scenario, "--scenario");
  // One controller, or several compared on the same episodes.
  std::vector<eval::ControllerKind> controllers;
  for (const std::string_view name : comma_list(o.controller)) {
    const eval::ControllerKind k = eval::parse_controller(name, "--controller");
    if (std::find(controllers.begin(), controllers.end(), k) != controllers.end()) {
      throw ConfigError("--controller = \"" + o.controller + "\": a controller is named twice");
    }
    controllers.push_back(k);
  }
  base.controller = controllers.front();
  for (const eval::ControllerKind k : controllers) {
    if (k == eval::ControllerKind::Policy && o.model.empty()) {
      throw ConfigError("--model is required for --controller policy (or choose --controller "
                        "expert|sequential|ibvs)");
    }
  }
  base.perception = perception_from(o);
  base.model = o.model;
  base.episodes = o.episodes;
  base.seed = o.seed;
  base.fov_deg = o.fov;
  base.motion = eval::parse_motion(o.motion, "--motion");
  base.precision = o.precision;
  base.align_fingers = o.align_fingers;
  base.expert_feed_forward = o.feed_forward;
  base.funnel_slope = o.funnel;
  const bool feed_forward_applies = std::all_of(
      controllers.begin(), controllers.end(), [](eval::ControllerKind k) {
        return k == eval::ControllerKind::Expert || k == eval::ControllerKind::Sequential;
      });
  if (o.feed_forward && !feed_forward_applies) {
    throw ConfigError("--feed-forward applies to --controller expert or sequential (the "
                      "controller is " + o.controller + ")");
  }
  base.threads = o.threads;
  base.latency_s = o.latency;
  base.image_size = o.image_size;
  base.camera_resolution = o.camera_resolution;
  if (o.gripper == "physical") {
    base.gripper = sim::WorldConfig::Gripper::Physical;
  } else if (o.gripper == "virtual") {
    base.gripper = sim::WorldConfig::Gripper::Virtual;
  } else {
    throw ConfigError("--gripper = \"" + o.gripper + "\": expected physical or virtual");
  }
  base.objects = sim::parse_shape_list(o.object, "--object");
  base.program.grasp_force = o.grasp_force;
  base.sequential_open = o.sequential_open;
  base.ibvs_close_on_converge = o.ibvs_close_on_converge;
  base.limits.head_precision = nn::parse_head_precision(o.head_precision, "--head-precision");
  base.max_time_s = o.max_time > 0 ? o.max_time : (o.precision ? 12.0 : 8.0);
  if (base.scenario == eval::Scenario::Dynamic && o.max_time <= 0) base.max_time_s = 10.0;
  if (!o.ball_radius.empty()) {
    const std::vector<double> r = parse_number_list(o.ball_radius, "--ball-radius");
    if (r.size() != 2) {
      throw ConfigError("--ball-radius = \"" + o.ball_radius +
                        "\": expected MIN,MAX in metres, e.g. 0.025,0.035");
    }
    base.ball_radius_min = r[0];
    base.ball_radius_max = r[1];
  }
  const std::vector<double> tilts = parse_number_list(o.tilt, "--tilt");
  const std::vector<double> speeds = parse_number_list(o.target_speed, "--target-speed");
  const std::vector<double> scales = parse_number_list(o.noise_scale, "--noise-scale");
  if (speed_given && base.scenario != eval::Scenario::Dynamic) {
    throw ConfigError("--target-speed applies to --scenario dynamic only (the scenario is " +
                      o.scenario + ")");
  }
  if (tilt_given && base.scenario == eval::Scenario::Side) {
    throw ConfigError("--tilt applies to the table scenarios (static, dynamic): in the side "
                      "scenario the ball is held in the air");
  }
  if ((tilts.size() > 1) + (speeds.size() > 1) + (scales.size() > 1) > 1) {
    throw ConfigError("--tilt, --target-speed and --noise-scale: sweep one at a time");
  }
  if (scales.size() > 1 && !base.perception.noise.any()) {
    throw ConfigError("--noise-scale sweeps the --detection-noise given: give one, e.g. "
                      "--detection-noise centre_jitter_px=2,size_jitter=0.05,dropout_rate=0.1");
  }
  if (!o.video.empty() && o.video.extension() != ".mp4") {
    throw ConfigError("--video = " + o.video.string() + ": expected a file name ending in .mp4");
  }
  if (!o.json.empty()) check_output_path(o.json, "--json");
  if (!o.video.empty()) check_output_path(o.video, "--video");

  if (!o.camera_frames.empty() && base.perception.camera != eval::CameraKind::Rgb) {
    throw ConfigError("--camera-frames writes the colour camera's frames: add --camera rgb");
  }

  const std::string parameter = speeds.size() > 1   ? "target_speed"
                                : scales.size() > 1 ? "noise_scale"
                                                    : "tilt_deg";
  // points[controller][sweep point]
  std::vector<std::vector<eval::EvalConfig>> points(controllers.size());
  for (std::size_t k = 0; k < controllers.size(); ++k) {
    for (double t : tilts) {
      for (double s : speeds) {
        for (double n : scales) {
          eval::EvalConfig c = base;
          c.controller = controllers[k];
          c.tilt_deg = t;
          c.target_speed = s;
          c.perception.noise_scale = n;
          c.validate();  // every point, before any work
          points[k].push_back(c);
        }
      }
    }
  }
  const bool sweep = points.front().size() > 1;

  std::vector<std::vector<eval::Evaluation>> results(controllers.size());
  std::vector<const eval::Evaluation*> all;
  for (std::size_t k = 0; k < controllers.size(); ++k) {
    for (const eval::EvalConfig& c : points[k]) {
      std::string label = "eval " + std::string(eval::controller_name(c.controller)) + "/" +
                          std::string(eval::scenario_name(c.scenario));
      if (sweep) {
        char b[64];
        std::snprintf(b, sizeof b, " %s %g", parameter.c_str(), eval::sweep_value(c, parameter));
        label += b;
      }
      Progress progress(label, static_cast<std::uint64_t>(c.episodes), "episodes");
      eval::EvaluateOptions options;
      options.keep_traces = !o.plots.empty();
      options.on_progress = [&](int done, int) {
        progress.update(static_cast<std::uint64_t>(done));
      };
      options.cancel = &stop_requested();  // set by an embedding program (stop_request.hpp)
      results[k].push_back(eval::evaluate(c, options));
      if (results[k].back().cancelled) throw_interrupted("eval: interrupted, nothing written");
      progress.finish();
    }
  }
  for (const auto& per_controller : results) {
    for (const eval::Evaluation& e : per_controller) all.push_back(&e);
  }

  for (const eval::Evaluation* ep : all) {
    const eval::Evaluation& e = *ep;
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

  const auto name_of = [&](std::size_t k) { return std::string(eval::controller_name(controllers[k])); };
  if (!o.plots.empty()) {
    std::vector<fs::path> files;
    std::vector<std::pair<std::string, const eval::Evaluation*>> runs;
    std::vector<std::pair<std::string, std::vector<const eval::Evaluation*>>> sweeps;
    for (std::size_t k = 0; k < controllers.size(); ++k) {
      std::vector<const eval::Evaluation*> series;
      for (std::size_t i = 0; i < results[k].size(); ++i) {
        std::string prefix = controllers.size() > 1 ? name_of(k) + "_" : "";
        if (sweep) prefix += "point" + std::to_string(i) + "_";
        auto f = report::write_episode_figures(results[k][i], o.plots, prefix);
        files.insert(files.end(), f.begin(), f.end());
        series.push_back(&results[k][i]);
      }
      runs.emplace_back(name_of(k), &results[k].front());
      sweeps.emplace_back(name_of(k), series);
    }
    auto f = report::write_synergy_figure(runs, o.plots / "synergy.png");
    files.insert(files.end(), f.begin(), f.end());
    if (sweep) {
      auto g = report::write_sweep_figure(sweeps, parameter,
                                          o.plots / ("success_vs_" + parameter + ".png"));
      files.insert(files.end(), g.begin(), g.end());
    }
    std::printf("figures: %zu files in %s\n", files.size(), o.plots.c_str());
  }
  if (!o.video.empty()) {
    const eval::EpisodeResult r = report::write_episode_video(points.front().front(), 0, o.video);
    std::printf("video: %s (episode 0, %zu frames, %s)\n", o.video.c_str(), r.ticks.size(),
                eval::to_string(r.outcome));
  }
  if (!o.camera_frames.empty()) {
    const std::size_t n = report::write_camera_frames(points.front().front(), 0, o.camera_frames);
    std::printf("camera frames: %zu PNGs of episode 0 in %s\n", n, o.camera_frames.c_str());
  }
  if (!o.json.empty()) {
    const auto one = [&](std::size_t k) {
      return sweep ? eval::sweep_to_json(results[k], parameter) : eval::to_json(results[k].front());
    };
    if (controllers.size() == 1) {
      eval::write_json(o.json, one(0));
    } else {
      // Each controller's report as it would be alone.
      nlohmann::json j = {{"format", "seegrasp-eval-comparison"},
                          {"version", 1},
                          {"runs", nlohmann::json::array()}};
      for (std::size_t k = 0; k < controllers.size(); ++k) {
        j["runs"].push_back({{"controller", name_of(k)}, {"report", nlohmann::json::parse(one(k))}});
      }
      eval::write_json(o.json, j.dump(2) + "\n");
    }
    std::printf("json: %s\n", o.json.c_str());
  }
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  auto* cmd = app.add_subcommand(
      "eval",
      "Closed-loop evaluation on the simulated Panda through the public controller API (25 Hz "
      "controller, 1 kHz command filter), from random start poses on the rings with held-out "
      "seeds (docs/evaluation.md)");
  cmd->add_option("--model", o->model, "Model file (seegrasp train's model.safetensors); "
                                       "required for --controller policy")
      ->check(CLI::ExistingFile);
  cmd->add_option("--episodes", o->episodes, "Episodes (default 20)")->check(CLI::Range(1, 1000000));
  cmd->add_option("--seed", o->seed,
                  "Evaluation seed (default 1); its start poses never coincide with "
                  "`seegrasp generate --seed` of the same number")
      ->check(seed_number());
  cmd->add_option("--scenario", o->scenario,
                  "static (up-down grasp, ball on the table; default), side (camera looking "
                  "horizontally at a ball in the air) or dynamic (ball moving on the table)");
  cmd->add_option("--controller", o->controller,
                  "policy (the trained network; default), expert (ground-truth field, an upper "
                  "bound), sequential (expert motion, gripper pre-shaped to the object's width "
                  "+ 10 mm, closing after it stops), ibvs (classic IBVS with known intrinsics "
                  "and object size, pre-shaped, closing once its feature error is small); or a "
                  "comma-separated list to compare them on the same episodes (policy,ibvs)");
  cmd->add_option("--gripper", o->gripper,
                  "physical (default: the Franka Hand in Bullet grasps with force, lifts 10 cm "
                  "at 5 cm/s and holds 2 s; success = lifted) or virtual (the paper's geometric "
                  "success at convergence, no contacts)");
  cmd->add_option("--object", o->object,
                  "Object shape: sphere (default, what the policy is trained on), apple, "
                  "cylinder, box, or mix (all four, drawn per episode, reported per shape)");
  cmd->add_option("--grasp-force", o->grasp_force,
                  "Physical grasp: each pad's squeeze, N (default 20; the Franka Hand's "
                  "continuous maximum is 70)")
      ->check(CLI::Range(0.1, 70.0));
  cmd->add_flag("--sequential-open", o->sequential_open,
                "Sequential baseline with the gripper fully open until it stops (paper Fig. 11's "
                "traditional method) instead of pre-shaped");
  cmd->add_flag("--ibvs-close-on-converge", o->ibvs_close_on_converge,
                "IBVS baseline with the gripper fully open until it stops instead of pre-shaped "
                "and closing inside its feature-error tolerance");
  cmd->add_option("--fov", o->fov,
                  "Camera field of view, deg (default: the FOV the policy's model was trained "
                  "with, 70 for the baselines; the paper also evaluates 135)")
      ->check(CLI::Range(0.0, 179.999));
  auto* tilt = cmd->add_option(
      "--tilt", o->tilt,
      "Table tilt under the ball, deg in [0, 80), or a comma-separated list to sweep "
      "(default 0); the camera keeps its up-down approach (docs/evaluation.md)");
  auto* speed = cmd->add_option(
      "--target-speed", o->target_speed,
      "Ball speed in the dynamic scenario, m/s, or a comma-separated list to sweep "
      "(default 0.03)");
  cmd->add_option("--motion", o->motion,
                  "Ball motion in the dynamic scenario: line, circle (radius 5 cm) or mixed "
                  "(alternating; default)");
  cmd->add_option("--ball-radius", o->ball_radius,
                  "Object size range MIN,MAX in m: the ball's radius, the size the other shapes "
                  "are scaled by (default 0.025,0.035, the training range; the widest object "
                  "must fit the Franka Hand's 80 mm with 5 mm to spare on each side)");
  cmd->add_flag("--align-fingers", o->align_fingers,
                "On a tilted table: turn the hand about its approach axis at the start so the "
                "fingers close along the slope's level line (a grasp-planning choice; the iconic "
                "input and the camera-frame output turn with it)");
  cmd->add_option("--funnel", o->funnel,
                  "Expert and sequential: the expert field's funnel slope (default 0, the "
                  "straight approach; match the policy's data, e.g. 0.5; docs/expert.md)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--feed-forward", o->feed_forward,
                "Expert and sequential: add the ball's velocity to the field's command (the "
                "expert seegrasp dagger labels moving states with; default off: the field alone)");
  cmd->add_flag("--precision", o->precision,
                "Paper 5.5's protocol: stop threshold 0, run to standstill, report gamma and "
                "e_w at the end");
  cmd->add_option("--json", o->json, "Write the report (aggregate and per-episode rows) here, "
                                     "atomically");
  cmd->add_option("--plots", o->plots,
                  "Write figures (PNG) and their series (CSV) into this folder (created)");
  cmd->add_option("--video", o->video, "Write an MP4 of episode 0 (external view, camera view, "
                                       "iconic input, command)");
  cmd->add_option("--threads", o->threads,
                  "Episodes in parallel, each with its own simulator and controller (default 0 = "
                  "all cores); results do not depend on it")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--max-time", o->max_time,
                  "Simulated seconds for the approach (default 8; dynamic 10; precision 12); the "
                  "physical grasp, lift and hold come after it")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--latency", o->latency,
                  "Seconds from a camera frame to its command at the 1 kHz stage (default 0)")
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
                  "How the policy's inference session stores the network head: f32 (default), "
                  "bf16 or int8 (faster ticks; the accuracy cost is in docs/network.md)")
      ->check(CLI::IsMember({"f32", "bf16", "int8"}));
  // Perception (docs/perception.md).
  cmd->add_option("--camera", o->camera,
                  "exact (the object's exact silhouette; default) or rgb (the colour camera: "
                  "textured table, lit object, shadows, sensor noise)");
  cmd->add_option("--detector", o->detector,
                  "exact (the silhouette), hsv (in simulation: the rendered object's range), "
                  "hsv:H1,H2,S,V or onnx:PATH (a YOLOv5/v8 model); default exact, hsv with "
                  "--camera rgb");
  cmd->add_option("--detection-noise", o->detection_noise,
                  "Noise on every controller's detection: comma-separated NAME=VALUE of "
                  "centre_jitter_px, size_bias, size_jitter, jitter_probability, "
                  "occlusion_probability, occlusion_max_fraction, box_probability, "
                  "box_edge_jitter_px, dropout_rate, false_detection_rate, false_radius_min, "
                  "false_radius_max, latency_frames, or a base none|training (default none)");
  cmd->add_option("--noise-scale", o->noise_scale,
                  "Multiply the detection noise's magnitudes and rates by this, or sweep a "
                  "comma-separated list (default 1)");
  cmd->add_option("--distractors", o->distractors,
                  "Distractor objects around the target, N or MIN,MAX per episode (--camera rgb; "
                  "default 0)");
  cmd->add_flag("--vary-lighting", o->vary_lighting,
                "Light direction, strength and exposure drawn per episode (--camera rgb)");
  cmd->add_flag("--vary-sensor", o->vary_sensor,
                "Sensor noise, blur and motion blur drawn per episode (--camera rgb)");
  add_onnx_detector_options(cmd, o->onnx);
  cmd->add_option("--camera-frames", o->camera_frames,
                  "Write episode 0's colour camera frames (every 5th tick) beside the exact "
                  "silhouette and the controller's input, as PNGs into this folder (created)");
  cmd->callback([o, tilt, speed] { run_eval(*o, speed->count() > 0, tilt->count() > 0); });
}

}  // namespace seegrasp::cli
