#include "seegrasp/eval/evaluation.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/untrusted_text.hpp"
#include "seegrasp/core/warning.hpp"
#include "seegrasp/eval/episode_runner.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/robot_description.hpp"

namespace seegrasp::eval {

namespace {

using Json = nlohmann::ordered_json;

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
Json mm(double v) { return number(v * 1e3); }

double percentile(std::vector<double> values, double p) {
  std::erase_if(values, [](double v) { return !std::isfinite(v); });
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double position = p * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(position));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (position - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

// Upper edges (m) of the distance bins of the synergy table.
constexpr double kSynergyBins[] = {0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32};

Json config_json(const EvalConfig& c) {
  Json j;
  j["scenario"] = std::string(scenario_name(c.scenario));
  j["controller"] = std::string(controller_name(c.controller));
  j["model"] = c.controller == ControllerKind::Policy ? Json(c.model.string()) : Json(nullptr);
  j["episodes"] = c.episodes;
  j["seed"] = c.seed;
  j["fov_deg"] = c.fov_deg;
  j["perception"] = c.perception.describe();
  j["tilt_deg"] = c.tilt_deg;
  j["align_fingers"] = c.align_fingers;
  if (c.expert_feed_forward) j["expert_feed_forward"] = true;
  j["funnel_slope"] = c.funnel_slope;
  j["target_speed_m_s"] = c.scenario == Scenario::Dynamic ? Json(c.target_speed) : Json(nullptr);
  j["motion"] =
      c.scenario == Scenario::Dynamic ? Json(std::string(motion_name(c.motion))) : Json(nullptr);
  j["circle_radius_m"] = c.circle_radius;
  j["ball_radius_m"] = {c.ball_radius_min, c.ball_radius_max};
  Json shapes = Json::array();
  for (const sim::ObjectShape::Kind k : c.objects) shapes.push_back(std::string(sim::shape_name(k)));
  j["objects"] = shapes;
  const bool physical = c.gripper == sim::WorldConfig::Gripper::Physical;
  j["gripper"] = std::string(sim::gripper_name(c.gripper));
  if (physical) {
    const GraspProgram& p = c.program;
    j["grasp_program"] = {{"grasp_force_n", p.grasp_force},
                          {"grasp_speed_m_s", p.grasp_speed},
                          {"grasp_timeout_s", p.grasp_timeout_s},
                          {"lift_height_m", p.lift_height},
                          {"lift_speed_m_s", p.lift_speed},
                          {"hold_s", p.hold_s},
                          {"lifted_height_m", p.lifted_height},
                          {"knock_distance_m", p.knock_distance},
                          {"support_touch_force_n", p.support_touch_force},
                          {"pad_touch_force_n", p.pad_touch_force}};
    j["object_mass_kg"] = {c.mass_min, c.mass_max};
    j["object_friction"] = {c.friction_min, c.friction_max};
  }
  if (c.controller == ControllerKind::Sequential) {
    j["sequential_gripper"] = c.sequential_open ? "open until converged" : "pre-shaped";
    j["preshape_margin_m"] = c.preshape_margin;
  }
  j["precision"] = c.precision;
  j["image_size"] = c.image_size;
  j["camera_resolution"] = c.camera_resolution;
  j["max_time_s"] = c.approach_time_s();
  j["latency_s"] = c.latency_s;
  j["limits"] = c.limits.to_string();
  j["success"] = {{"position_tolerance_fraction_of_radius", c.success.position_tolerance_fraction},
                  {"width_tolerance_m", c.success.width_tolerance},
                  {"hold_ticks", c.success.hold_ticks},
                  {"finger_tip_depth_m", c.success.finger_tip_depth},
                  {"finger_thickness_m", c.success.finger_thickness},
                  {"finger_breadth_m", c.success.finger_breadth},
                  {"table_clearance_m", c.success.table_clearance},
                  {"lost_target_s", c.success.lost_target_s},
                  {"standstill_speed_m_s", c.success.standstill_speed},
                  {"standstill_ticks", c.success.standstill_ticks}};
  if (c.controller == ControllerKind::Ibvs) {
    j["ibvs"] = {{"gain_at_zero", c.ibvs.gain_at_zero},
                 {"gain_at_infinity", c.ibvs.gain_at_infinity},
                 {"gain_slope", c.ibvs.gain_slope},
                 {"max_speed", c.ibvs.max_speed},
                 {"close_tolerance", c.ibvs_close_on_converge ? 0.0 : c.ibvs.close_tolerance},
                 {"gripper", c.ibvs_close_on_converge ? "open until converged"
                                                      : "pre-shaped, closes inside tolerance"},
                 {"preshape_margin_m", c.preshape_margin}};
  }
  j["arm_stepping"] = "World::substep per physics step (4 ms) with the mean of its 1 kHz "
                      "CommandFilter outputs, base frame";
  return j;
}

Json episode_json(const EpisodeResult& e) {
  Json j;
  j["index"] = e.index;
  j["success"] = e.success;
  j["outcome"] = to_string(e.outcome);
  j["object"] = std::string(sim::shape_name(e.object));
  j["ball_radius_m"] = e.ball_radius;
  j["object_width_m"] = e.object_width;
  j["grasp_distance_mm"] = mm(e.grasp_distance);
  j["ring"] = e.ring;
  j["start_distance_m"] = number(e.start_distance);
  j["ball_start_m"] = {number(e.base_p_ball_start.x()), number(e.base_p_ball_start.y()),
                       number(e.base_p_ball_start.z())};
  j["tilt_azimuth_deg"] = number(e.tilt_azimuth_deg);
  j["duration_s"] = number(e.duration_s);
  j["time_to_converge_s"] = number(e.time_to_converge_s);
  j["time_to_grasp_s"] = number(e.time_to_grasp_s);
  j["final_error_mm"] = mm(e.final_error);
  j["final_error_camera_mm"] = {mm(e.camera_final_error.x()), mm(e.camera_final_error.y()),
                                mm(e.camera_final_error.z())};
  j["final_width_mm"] = mm(e.final_width);
  j["table_clearance_mm"] = mm(e.table_clearance);
  j["standstill"] = e.standstill;
  j["mass_kg"] = number(e.mass);
  j["friction"] = number(e.friction);
  j["time_to_lift_s"] = number(e.time_to_lift_s);
  j["displacement_before_grasp_mm"] = mm(e.displacement_before_grasp);
  j["knocked"] = e.knocked;
  j["grasp_force_n"] = number(e.grasp_force);
  j["lift_height_mm"] = mm(e.lift_height);
  j["gamma"] = number(e.gamma);
  j["ew"] = number(e.ew);
  j["synergy_rank_correlation"] = number(e.synergy_rank_correlation);
  j["synergy_max_far"] = number(e.synergy_max_far);
  j["synergy_mean_near"] = number(e.synergy_mean_near);
  j["path_length_m"] = number(e.path_length);
  j["peak_speed_command_m_s"] = number(e.peak_speed_command);
  j["peak_accel_command_m_s2"] = number(e.peak_accel_command);
  j["peak_jerk_command_m_s3"] = number(e.peak_jerk_command);
  j["peak_accel_arm_m_s2"] = number(e.peak_accel_arm);
  j["peak_jerk_arm_m_s3"] = number(e.peak_jerk_arm);
  return j;
}

void put_aggregate(Json& j, const Aggregate& a, const std::vector<EpisodeResult>& episodes) {
  j["episodes"] = a.episodes;
  j["successes"] = a.successes;
  j["success_rate"] = a.success_rate;
  j["gamma_mean"] = number(a.gamma_mean);
  j["gamma_median"] = number(a.gamma_median);
  j["ew_mean"] = number(a.ew_mean);
  j["ew_abs_mean"] = number(a.ew_abs_mean);
  j["final_error_mm_median"] = number(a.final_error_mm_median);
  j["final_error_mm_mean"] = number(a.final_error_mm_mean);
  j["final_error_mm_p90"] = number(a.final_error_mm_p90);
  j["time_to_converge_s_median"] = number(a.time_to_converge_s_median);
  j["time_to_grasp_s_median"] = number(a.time_to_grasp_s_median);
  j["time_to_grasp_s_p10"] = number(a.time_to_grasp_s_p10);
  j["time_to_grasp_s_p90"] = number(a.time_to_grasp_s_p90);
  j["physical"] = a.physical;
  j["lift_success_rate"] = number(a.lift_success_rate);
  j["knocked_rate"] = number(a.knocked_rate);
  j["time_to_lift_s_median"] = number(a.time_to_lift_s_median);
  j["time_to_lift_s_p10"] = number(a.time_to_lift_s_p10);
  j["time_to_lift_s_p90"] = number(a.time_to_lift_s_p90);
  j["displacement_before_grasp_mm_median"] = number(a.displacement_before_grasp_mm_median);
  j["displacement_before_grasp_mm_p90"] = number(a.displacement_before_grasp_mm_p90);
  j["grasp_force_n_median"] = number(a.grasp_force_n_median);
  if (!a.per_object.empty()) {
    Json per = Json::object();
    for (const Aggregate::PerObject& o : a.per_object) {
      per[o.shape] = {{"episodes", o.episodes},
                      {"successes", o.successes},
                      {"success_rate", o.episodes > 0 ? Json(static_cast<double>(o.successes) /
                                                             o.episodes)
                                                      : Json(nullptr)}};
    }
    j["per_object"] = per;
  }
  j["grasp_distance_mm_mean"] = number(a.grasp_distance_mm_mean);
  j["path_length_m_mean"] = number(a.path_length_m_mean);
  j["peak_accel_command_m_s2_max"] = number(a.peak_accel_command_max);
  j["peak_jerk_command_m_s3_max"] = number(a.peak_jerk_command_max);
  j["peak_accel_arm_m_s2_median"] = number(a.peak_accel_arm_median);
  j["peak_jerk_arm_m_s3_median"] = number(a.peak_jerk_arm_median);
  j["synergy_rank_correlation_mean"] = number(a.synergy_rank_correlation_mean);
  j["synergy_rank_correlation_pooled"] = number(a.synergy_rank_correlation_pooled);
  j["synergy_max_far"] = number(a.synergy_max_far);
  j["synergy_mean_near"] = number(a.synergy_mean_near);
  Json outcomes = Json::object();
  for (const auto& [name, count] : a.outcomes) outcomes[name] = count;
  j["outcomes"] = outcomes;
  // Mean synergy by distance to the grasp pose (the data of paper Fig. 11).
  Json bins = Json::array();
  double lower = 0.0;
  for (double upper : kSynergyBins) {
    double sum = 0;
    int count = 0;
    for (const EpisodeResult& e : episodes) {
      for (const SynergySample& s : e.synergy) {
        if (s.distance >= lower && s.distance < upper) {
          sum += s.synergy;
          ++count;
        }
      }
    }
    bins.push_back({{"distance_from_m", lower},
                    {"distance_to_m", upper},
                    {"samples", count},
                    {"synergy_mean", count > 0 ? Json(sum / count) : Json(nullptr)}});
    lower = upper;
  }
  j["synergy_by_distance"] = bins;
}

}  // namespace

Aggregate aggregate(const std::vector<EpisodeResult>& episodes) {
  Aggregate a;
  a.episodes = static_cast<int>(episodes.size());
  std::vector<double> gamma, ew, ew_abs, error_mm, converge, grasp, distance_mm, path, arm_a,
      arm_j, rank;
  std::vector<double> pooled_s, pooled_d, near;
  std::map<std::string, int> outcomes;
  std::vector<double> lift, displacement, force;
  std::map<sim::ObjectShape::Kind, Aggregate::PerObject> per_object;
  int knocked = 0;
  a.physical = !episodes.empty() && std::isfinite(episodes.front().mass);
  a.peak_accel_command_max = 0.0;
  a.peak_jerk_command_max = 0.0;
  for (const EpisodeResult& e : episodes) {
    if (e.success) ++a.successes;
    ++outcomes[to_string(e.outcome)];
    Aggregate::PerObject& o = per_object[e.object];
    o.shape = sim::shape_name(e.object);
    ++o.episodes;
    if (e.success) ++o.successes;
    if (e.knocked) ++knocked;
    if (e.outcome == Outcome::StartFailed) continue;
    lift.push_back(e.time_to_lift_s);
    displacement.push_back(e.displacement_before_grasp * 1e3);
    force.push_back(e.grasp_force);
    gamma.push_back(e.gamma);
    ew.push_back(e.ew);
    ew_abs.push_back(std::abs(e.ew));
    error_mm.push_back(e.final_error * 1e3);
    converge.push_back(e.time_to_converge_s);
    grasp.push_back(e.time_to_grasp_s);
    distance_mm.push_back(e.grasp_distance * 1e3);
    path.push_back(e.path_length);
    arm_a.push_back(e.peak_accel_arm);
    arm_j.push_back(e.peak_jerk_arm);
    rank.push_back(e.synergy_rank_correlation);
    near.push_back(e.synergy_mean_near);
    a.peak_accel_command_max = std::max(a.peak_accel_command_max, e.peak_accel_command);
    a.peak_jerk_command_max = std::max(a.peak_jerk_command_max, e.peak_jerk_command);
    if (std::isfinite(e.synergy_max_far)) {
      a.synergy_max_far = std::isnan(a.synergy_max_far) ? e.synergy_max_far
                                                        : std::max(a.synergy_max_far,
                                                                   e.synergy_max_far);
    }
    for (const SynergySample& s : e.synergy) {
      pooled_s.push_back(s.synergy);
      pooled_d.push_back(s.distance);
    }
  }
  a.success_rate = a.episodes > 0 ? static_cast<double>(a.successes) / a.episodes : 0.0;
  a.gamma_mean = mean(gamma);
  a.gamma_median = median(gamma);
  a.ew_mean = mean(ew);
  a.ew_abs_mean = mean(ew_abs);
  a.final_error_mm_median = median(error_mm);
  a.final_error_mm_mean = mean(error_mm);
  a.final_error_mm_p90 = percentile(error_mm, 0.9);
  a.time_to_converge_s_median = median(converge);
  a.time_to_grasp_s_median = median(grasp);
  a.time_to_grasp_s_p10 = percentile(grasp, 0.1);
  a.time_to_grasp_s_p90 = percentile(grasp, 0.9);
  if (a.physical) {
    a.lift_success_rate = a.success_rate;
    a.knocked_rate = a.episodes > 0 ? static_cast<double>(knocked) / a.episodes : 0.0;
    a.time_to_lift_s_median = median(lift);
    a.time_to_lift_s_p10 = percentile(lift, 0.1);
    a.time_to_lift_s_p90 = percentile(lift, 0.9);
    a.displacement_before_grasp_mm_median = median(displacement);
    a.displacement_before_grasp_mm_p90 = percentile(displacement, 0.9);
    a.grasp_force_n_median = median(force);
  }
  if (per_object.size() > 1) {
    for (const auto& [kind, o] : per_object) a.per_object.push_back(o);
  }
  a.grasp_distance_mm_mean = mean(distance_mm);
  a.path_length_m_mean = mean(path);
  a.peak_accel_arm_median = median(arm_a);
  a.peak_jerk_arm_median = median(arm_j);
  a.synergy_rank_correlation_mean = mean(rank);
  a.synergy_rank_correlation_pooled = spearman(pooled_s, pooled_d);
  a.synergy_mean_near = mean(near);
  a.outcomes.assign(outcomes.begin(), outcomes.end());
  return a;
}

Evaluation evaluate(const EvalConfig& config, const EvaluateOptions& options) {
  config.validate();
  const auto started = std::chrono::steady_clock::now();
  const sim::RobotDescription robot = sim::panda::load();
  // Read once for the whole run; every episode's controller shares it.
  const std::shared_ptr<const nn::Model> model = load_policy_model(config);
  // Fail here, in the calling thread, with the config's own message if it cannot run.
  EpisodeRunner first(config, robot, model);
  if (model && config.fov_deg > 0) {
    const nn::ModelSetup& s = *model->setup;
    if (config.fov_deg < s.camera_fov_deg_min - 1e-9 ||
        config.fov_deg > s.camera_fov_deg_max + 1e-9) {
      std::ostringstream out;
      out << config.model.string() << ": evaluating at a camera FOV of " << config.fov_deg
          << " deg, outside the " << s.camera_fov_deg_min;
      if (s.camera_fov_deg_max != s.camera_fov_deg_min) out << "-" << s.camera_fov_deg_max;
      out << " deg the model was trained with: the hand stops at another distance";
      warn(out.str());
    }
  }

  Evaluation result;
  result.config = first.config();
  result.episodes.resize(static_cast<std::size_t>(config.episodes));
  int threads = config.threads > 0 ? config.threads
                                   : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, config.episodes);

  std::atomic<int> next{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::condition_variable changed;
  int done = 0;
  std::exception_ptr failure;
  auto work = [&](EpisodeRunner& runner) {
    try {
      for (int i = next++; i < config.episodes && !stop; i = next++) {
        EpisodeOptions episode_options;
        episode_options.keep_trace = options.keep_traces;
        if (options.prepare_episode) {
          options.prepare_episode(static_cast<std::uint64_t>(i), episode_options);
        }
        EpisodeResult r = runner.run(static_cast<std::uint64_t>(i), episode_options);
        std::lock_guard<std::mutex> lock(mutex);
        result.episodes[static_cast<std::size_t>(i)] = std::move(r);
        ++done;
        changed.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
      stop = true;
      changed.notify_all();
    }
  };
  std::vector<std::thread> workers;
  workers.reserve(static_cast<std::size_t>(threads));
  workers.emplace_back([&] { work(first); });
  for (int t = 1; t < threads; ++t) {
    workers.emplace_back([&] {
      try {
        EpisodeRunner runner(config, robot, model);
        work(runner);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        stop = true;
        changed.notify_all();
      }
    });
  }
  {
    std::unique_lock<std::mutex> lock(mutex);
    int reported = -1;
    while (true) {
      changed.wait_for(lock, std::chrono::milliseconds(200));
      const bool finished = done >= config.episodes || stop;
      if (options.on_progress && done != reported) {
        reported = done;
        const int d = done;
        lock.unlock();
        options.on_progress(d, config.episodes);
        lock.lock();
      }
      if (finished) break;
    }
  }
  for (std::thread& t : workers) t.join();
  if (failure) std::rethrow_exception(failure);
  result.aggregate = aggregate(result.episodes);
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

std::string to_json(const Evaluation& e) {
  Json j;
  j["format"] = "seegrasp-eval";
  j["version"] = 1;
  j["config"] = config_json(e.config);
  put_aggregate(j, e.aggregate, e.episodes);
  Json rows = Json::array();
  for (const EpisodeResult& r : e.episodes) rows.push_back(episode_json(r));
  j["per_episode"] = rows;
  return j.dump(2) + "\n";
}

double sweep_value(const EvalConfig& config, const std::string& parameter) {
  if (parameter == "tilt_deg") return config.tilt_deg;
  if (parameter == "target_speed") return config.target_speed;
  if (parameter == "noise_scale") return config.perception.noise_scale;
  throw ConfigError("sweep_value: unknown sweep parameter \"" + parameter +
                    "\": expected tilt_deg, target_speed or noise_scale");
}

std::string sweep_to_json(const std::vector<Evaluation>& points, const std::string& parameter) {
  Json j;
  j["format"] = "seegrasp-eval";
  j["version"] = 1;
  j["sweep_parameter"] = parameter;
  std::vector<EpisodeResult> all;
  Json sweep = Json::array();
  for (const Evaluation& e : points) {
    Json p;
    p["value"] = sweep_value(e.config, parameter);
    p["config"] = config_json(e.config);
    put_aggregate(p, e.aggregate, e.episodes);
    Json rows = Json::array();
    for (const EpisodeResult& r : e.episodes) rows.push_back(episode_json(r));
    p["per_episode"] = rows;
    sweep.push_back(p);
    all.insert(all.end(), e.episodes.begin(), e.episodes.end());
  }
  // The pooled aggregate over every point, so the required top-level keys are there too.
  put_aggregate(j, aggregate(all), all);
  j["sweep"] = sweep;
  return j.dump(2) + "\n";
}

void write_json(const std::filesystem::path& path, const std::string& text) {
  write_file_atomically(path, text);
}

Aggregate aggregate_from_json(std::string_view text, std::string_view source) {
  check_json_nesting(text, source);
  const Json j = Json::parse(text, nullptr, false);
  const std::string where(source);
  if (!j.is_object() || j.value("format", std::string()) != "seegrasp-eval") {
    throw FormatError(where +
                      ": not an evaluation written by seegrasp eval (format "
                      "\"seegrasp-eval\")");
  }
  const auto real = [&](const char* key) {
    if (!j.contains(key) || j[key].is_null()) return kNaN;
    if (!j[key].is_number()) {
      throw FormatError(where + ": " + key + " = " + j[key].dump() + ": expected a number");
    }
    return j[key].get<double>();
  };
  const auto count = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number_integer()) {
      throw FormatError(where + ": " + key + ": expected an integer");
    }
    return j[key].get<int>();
  };
  Aggregate a;
  a.episodes = count("episodes");
  a.successes = count("successes");
  a.success_rate = real("success_rate");
  a.gamma_mean = real("gamma_mean");
  a.gamma_median = real("gamma_median");
  a.ew_mean = real("ew_mean");
  a.ew_abs_mean = real("ew_abs_mean");
  a.final_error_mm_median = real("final_error_mm_median");
  a.final_error_mm_mean = real("final_error_mm_mean");
  a.final_error_mm_p90 = real("final_error_mm_p90");
  a.time_to_converge_s_median = real("time_to_converge_s_median");
  a.time_to_grasp_s_median = real("time_to_grasp_s_median");
  a.grasp_distance_mm_mean = real("grasp_distance_mm_mean");
  a.path_length_m_mean = real("path_length_m_mean");
  a.peak_accel_command_max = real("peak_accel_command_m_s2_max");
  a.peak_jerk_command_max = real("peak_jerk_command_m_s3_max");
  a.peak_accel_arm_median = real("peak_accel_arm_m_s2_median");
  a.peak_jerk_arm_median = real("peak_jerk_arm_m_s3_median");
  a.synergy_rank_correlation_mean = real("synergy_rank_correlation_mean");
  a.synergy_rank_correlation_pooled = real("synergy_rank_correlation_pooled");
  a.synergy_max_far = real("synergy_max_far");
  a.synergy_mean_near = real("synergy_mean_near");
  a.time_to_grasp_s_p10 = real("time_to_grasp_s_p10");
  a.time_to_grasp_s_p90 = real("time_to_grasp_s_p90");
  a.physical = j.value("physical", false);
  a.lift_success_rate = real("lift_success_rate");
  a.knocked_rate = real("knocked_rate");
  a.time_to_lift_s_median = real("time_to_lift_s_median");
  a.time_to_lift_s_p10 = real("time_to_lift_s_p10");
  a.time_to_lift_s_p90 = real("time_to_lift_s_p90");
  a.displacement_before_grasp_mm_median = real("displacement_before_grasp_mm_median");
  a.displacement_before_grasp_mm_p90 = real("displacement_before_grasp_mm_p90");
  a.grasp_force_n_median = real("grasp_force_n_median");
  if (j.contains("per_object")) {
    if (!j["per_object"].is_object()) throw FormatError(where + ": per_object: expected an object");
    for (const auto& [shape, o] : j["per_object"].items()) {
      if (!o.is_object() || !o.contains("episodes") || !o["episodes"].is_number_integer() ||
          !o.contains("successes") || !o["successes"].is_number_integer()) {
        throw FormatError(where + ": per_object." + shape +
                          ": expected {episodes, successes} integers");
      }
      a.per_object.push_back(
          {shape, o["episodes"].get<int>(), o["successes"].get<int>()});
    }
  }
  if (j.contains("outcomes")) {
    if (!j["outcomes"].is_object()) throw FormatError(where + ": outcomes: expected an object");
    for (const auto& [name, n] : j["outcomes"].items()) {
      if (!n.is_number_integer()) {
        throw FormatError(where + ": outcomes." + name + ": expected an integer");
      }
      a.outcomes.emplace_back(name, n.get<int>());
    }
  }
  return a;
}

}  // namespace seegrasp::eval
