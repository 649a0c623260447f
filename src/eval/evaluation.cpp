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

// The physical grasp's program and the object's material.
Json grasp_program_json(const EvalConfig& c) {
  const GraspProgram& p = c.program;
  return {{"grasp_force_n", p.grasp_force},
          {"grasp_speed_m_s", p.grasp_speed},
          {"grasp_timeout_s", p.grasp_timeout_s},
          {"lift_height_m", p.lift_height},
          {"lift_speed_m_s", p.lift_speed},
          {"hold_s", p.hold_s},
          {"lifted_height_m", p.lifted_height},
          {"knock_distance_m", p.knock_distance},
          {"support_touch_force_n", p.support_touch_force},
          {"pad_touch_force_n", p.pad_touch_force},
          {"collision_reflex_force_n",
           p.collision_reflex_force ? Json(*p.collision_reflex_force) : Json(nullptr)}};
}

Json success_json(const SuccessCriteria& s) {
  return {{"position_tolerance_fraction_of_radius", s.position_tolerance_fraction},
          {"width_tolerance_m", s.width_tolerance},
          {"hold_ticks", s.hold_ticks},
          {"finger_tip_depth_m", s.finger_tip_depth},
          {"finger_thickness_m", s.finger_thickness},
          {"finger_breadth_m", s.finger_breadth},
          {"table_clearance_m", s.table_clearance},
          {"lost_target_s", s.lost_target_s},
          {"standstill_speed_m_s", s.standstill_speed},
          {"standstill_ticks", s.standstill_ticks}};
}

Json ibvs_json(const EvalConfig& c) {
  return {{"gain_at_zero", c.ibvs.gain_at_zero},
          {"gain_at_infinity", c.ibvs.gain_at_infinity},
          {"gain_slope", c.ibvs.gain_slope},
          {"max_speed", c.ibvs.max_speed},
          {"close_tolerance", c.ibvs_close_on_converge ? 0.0 : c.ibvs.close_tolerance},
          {"gripper", c.ibvs_close_on_converge ? "open until converged"
                                               : "pre-shaped, closes inside tolerance"},
          {"preshape_margin_m", c.preshape_margin}};
}

Json clutter_json(const ClutterConfig& c) {
  return {{"neighbours", {c.neighbours_min, c.neighbours_max}},
          {"distance_m", {c.distance_min, c.distance_max}},
          {"gap_min_m", c.gap_min},
          {"size_m", {c.size_min, c.size_max}},
          {"can_height_m", {c.can_height_min, c.can_height_max}},
          {"carton_half_height_m", {c.carton_half_height_min, c.carton_half_height_max}},
          {"disturbed_distance_m", c.disturbed_distance},
          {"bodies", "rigid (physical gripper), drawn by the colour camera"}};
}

// The scene: where the object is and how it moves.
void put_scene(Json& j, const EvalConfig& c) {
  j["tilt_deg"] = c.tilt_deg;
  j["align_fingers"] = c.align_fingers;
  j["turn_hand"] = c.turn_hand;
  j["target_speed_m_s"] = c.scenario == Scenario::Dynamic ? Json(c.target_speed) : Json(nullptr);
  j["motion"] =
      c.scenario == Scenario::Dynamic ? Json(std::string(motion_name(c.motion))) : Json(nullptr);
  j["circle_radius_m"] = c.circle_radius;
  j["clutter"] = c.scenario == Scenario::Clutter ? clutter_json(c.clutter) : Json(nullptr);
  j["ball_radius_m"] = {c.ball_radius_min, c.ball_radius_max};
  const double bracket = c.bracket_reach.value_or(0.0);
  j["camera_mount"] =
      bracket > 0 ? Json{{"bracket_reach_m", bracket},
                         {"size_classes", c.size_classes},
                         {"size_class_range_m", {c.size_class_range[0], c.size_class_range[1]}}}
                  : Json("adjustable: each object's stopping distance behind the TCP");
  Json shapes = Json::array();
  for (const sim::ObjectShape::Kind k : c.objects) shapes.push_back(std::string(sim::shape_name(k)));
  j["objects"] = shapes;
}

Json config_json(const EvalConfig& c) {
  Json j;
  j["scenario"] = std::string(scenario_name(c.scenario));
  j["controller"] = std::string(controller_name(c.controller));
  j["model"] = c.controller == ControllerKind::Policy ? Json(c.model.string()) : Json(nullptr);
  j["episodes"] = c.episodes;
  j["seed"] = c.seed;
  j["fov_deg"] = c.fov_deg;
  j["perception"] = c.perception.describe();
  put_scene(j, c);
  if (c.expert_feed_forward) j["expert_feed_forward"] = true;
  j["funnel_slope"] = c.funnel_slope;
  j["gripper"] = std::string(sim::gripper_name(c.gripper));
  if (c.gripper == sim::WorldConfig::Gripper::Physical) {
    j["grasp_program"] = grasp_program_json(c);
    j["mass_model"] = std::string(mass_model_name(c.mass_model));
    if (c.mass_model == MassModel::Uniform) j["object_mass_kg"] = {c.mass_min, c.mass_max};
    j["object_friction"] = {c.friction_min, c.friction_max};
  }
  if (c.controller == ControllerKind::Sequential) {
    j["sequential_gripper"] = c.sequential_open ? "open until converged" : "pre-shaped";
    j["preshape_margin_m"] = c.preshape_margin;
    j["sequential_close"] =
        c.sequential_trigger
            ? Json{{"feature_error", c.sequential_trigger->close_error},
                   {"steady_ticks", c.sequential_trigger->steady_ticks}}
            : Json("at convergence");
  }
  j["precision"] = c.precision;
  j["image_size"] = c.image_size;
  j["camera_resolution"] = c.camera_resolution;
  j["max_time_s"] = c.approach_time_s();
  j["latency_s"] = c.latency_s;
  j["hand_in_view"] = c.hand_in_view;
  j["limits"] = c.limits.to_string();
  j["success"] = success_json(c.success);
  if (c.controller == ControllerKind::Ibvs) j["ibvs"] = ibvs_json(c);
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
  j["object_size_m"] = e.object_size;
  j["size_class"] = e.size_class >= 0 ? Json(e.size_class) : Json(nullptr);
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
  j["contact_force_before_grasp_n"] = number(e.peak_contact_force_before_grasp);
  j["grasp_force_n"] = number(e.grasp_force);
  j["neighbours"] = e.neighbours;
  j["neighbour_displacement_mm"] = mm(e.neighbour_displacement);
  j["neighbour_disturbed"] = e.neighbour_disturbed;
  j["lift_height_mm"] = mm(e.lift_height);
  j["gamma"] = number(e.gamma);
  j["ew"] = number(e.ew);
  j["yaw_rate_rad_s"] = number(e.yaw_rate);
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

// The aggregate's numbers as they appear in the report, in its order: one table for the writer
// (put_aggregate) and the reader (aggregate_from_json), so that they cannot disagree. "physical"
// and the per-object rows sit after kRealsBeforePhysical entries.
struct RealField {
  const char* key;
  double Aggregate::*member;
};
constexpr RealField kRealFields[] = {
    {"success_rate", &Aggregate::success_rate},
    {"gamma_mean", &Aggregate::gamma_mean},
    {"gamma_median", &Aggregate::gamma_median},
    {"ew_mean", &Aggregate::ew_mean},
    {"ew_abs_mean", &Aggregate::ew_abs_mean},
    {"gamma_at_target_mean", &Aggregate::gamma_at_target_mean},
    {"gamma_at_target_median", &Aggregate::gamma_at_target_median},
    {"gamma_at_target_p90", &Aggregate::gamma_at_target_p90},
    {"ew_abs_at_target_mean", &Aggregate::ew_abs_at_target_mean},
    {"ew_abs_at_target_median", &Aggregate::ew_abs_at_target_median},
    {"ew_abs_at_target_p90", &Aggregate::ew_abs_at_target_p90},
    {"yaw_rate_abs_at_target_median", &Aggregate::yaw_rate_abs_at_target_median},
    {"yaw_rate_abs_at_target_p90", &Aggregate::yaw_rate_abs_at_target_p90},
    {"final_error_mm_median", &Aggregate::final_error_mm_median},
    {"final_error_mm_mean", &Aggregate::final_error_mm_mean},
    {"final_error_mm_p90", &Aggregate::final_error_mm_p90},
    {"time_to_converge_s_median", &Aggregate::time_to_converge_s_median},
    {"time_to_grasp_s_median", &Aggregate::time_to_grasp_s_median},
    {"time_to_grasp_s_p10", &Aggregate::time_to_grasp_s_p10},
    {"time_to_grasp_s_p90", &Aggregate::time_to_grasp_s_p90},
    {"lift_success_rate", &Aggregate::lift_success_rate},
    {"knocked_rate", &Aggregate::knocked_rate},
    {"collision_reflex_rate", &Aggregate::collision_reflex_rate},
    {"time_to_lift_s_median", &Aggregate::time_to_lift_s_median},
    {"time_to_lift_s_p10", &Aggregate::time_to_lift_s_p10},
    {"time_to_lift_s_p90", &Aggregate::time_to_lift_s_p90},
    {"displacement_before_grasp_mm_median", &Aggregate::displacement_before_grasp_mm_median},
    {"displacement_before_grasp_mm_p90", &Aggregate::displacement_before_grasp_mm_p90},
    {"grasp_force_n_median", &Aggregate::grasp_force_n_median},
    {"contact_force_before_grasp_n_median", &Aggregate::contact_force_before_grasp_n_median},
    {"contact_force_before_grasp_n_p90", &Aggregate::contact_force_before_grasp_n_p90},
    {"contact_force_before_grasp_n_max", &Aggregate::contact_force_before_grasp_n_max},
    {"neighbour_disturbed_rate", &Aggregate::neighbour_disturbed_rate},
    {"grasp_distance_mm_mean", &Aggregate::grasp_distance_mm_mean},
    {"path_length_m_mean", &Aggregate::path_length_m_mean},
    {"peak_accel_command_m_s2_max", &Aggregate::peak_accel_command_max},
    {"peak_jerk_command_m_s3_max", &Aggregate::peak_jerk_command_max},
    {"peak_accel_arm_m_s2_median", &Aggregate::peak_accel_arm_median},
    {"peak_jerk_arm_m_s3_median", &Aggregate::peak_jerk_arm_median},
    {"synergy_rank_correlation_mean", &Aggregate::synergy_rank_correlation_mean},
    {"synergy_rank_correlation_pooled", &Aggregate::synergy_rank_correlation_pooled},
    {"synergy_max_far", &Aggregate::synergy_max_far},
    {"synergy_mean_near", &Aggregate::synergy_mean_near},
};
constexpr std::size_t kRealsBeforePhysical = 18;  // up to time_to_grasp_s_p90

struct CountField {
  const char* key;
  int Aggregate::*member;
};
constexpr CountField kCountFields[] = {{"episodes", &Aggregate::episodes},
                                       {"successes", &Aggregate::successes},
                                       {"at_target", &Aggregate::at_target},
                                       {"not_at_target", &Aggregate::not_at_target}};

void put_aggregate(Json& j, const Aggregate& a, const std::vector<EpisodeResult>& episodes) {
  for (const CountField& f : kCountFields) j[f.key] = a.*f.member;
  for (std::size_t i = 0; i < std::size(kRealFields); ++i) {
    if (i == kRealsBeforePhysical) j["physical"] = a.physical;
    j[kRealFields[i].key] = number(a.*kRealFields[i].member);
  }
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
  Json sizes = Json::array();
  for (const Aggregate::PerSize& b : a.per_size) {
    sizes.push_back({{"size_mm", {1e3 * b.size_min, 1e3 * b.size_max}},
                     {"episodes", b.episodes},
                     {"successes", b.successes},
                     {"success_rate", b.episodes > 0 ? Json(static_cast<double>(b.successes) /
                                                            b.episodes)
                                                     : Json(nullptr)}});
  }
  j["per_size_bin"] = sizes;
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

bool reached_target(const EpisodeResult& e) {
  return e.standstill || std::isfinite(e.time_to_converge_s);
}

namespace {

// Every episode's figures, one vector per field (those that did not start left out).
struct EpisodeSamples {
  std::vector<double> gamma, ew, ew_abs, error_mm, converge, grasp, distance_mm, path, arm_a,
      arm_j, rank, near;
  std::vector<double> pooled_synergy, pooled_distance;  // every tick of every episode
  std::vector<double> lift, displacement_mm, force, contact_force;
  std::vector<double> gamma_at_target, ew_abs_at_target, yaw_abs_at_target;
  std::map<std::string, int> outcomes;
  std::map<sim::ObjectShape::Kind, Aggregate::PerObject> per_object;
  std::map<int, Aggregate::PerSize> per_size;
  int knocked = 0;
  int with_neighbours = 0, neighbour_disturbed = 0;
};

// Counts and maxima go straight into the aggregate; the rest is gathered for the statistics.
void collect(const EpisodeResult& e, Aggregate& a, EpisodeSamples& s) {
  if (e.success) ++a.successes;
  ++s.outcomes[to_string(e.outcome)];
  Aggregate::PerObject& o = s.per_object[e.object];
  o.shape = sim::shape_name(e.object);
  ++o.episodes;
  if (e.success) ++o.successes;
  if (e.knocked) ++s.knocked;
  Aggregate::PerSize& bin = s.per_size[e.size_bin];
  bin.size_min = e.size_bin_min;
  bin.size_max = e.size_bin_max;
  ++bin.episodes;
  if (e.success) ++bin.successes;
  if (e.neighbours > 0) ++s.with_neighbours;
  if (e.neighbour_disturbed) ++s.neighbour_disturbed;
  if (e.outcome == Outcome::StartFailed) return;
  s.lift.push_back(e.time_to_lift_s);
  s.displacement_mm.push_back(e.displacement_before_grasp * 1e3);
  s.force.push_back(e.grasp_force);
  s.contact_force.push_back(e.peak_contact_force_before_grasp);
  s.gamma.push_back(e.gamma);
  s.ew.push_back(e.ew);
  // At the target: the arm stopped there (the latch, or the precision protocol's standstill).
  if (reached_target(e)) {
    ++a.at_target;
    s.gamma_at_target.push_back(e.gamma);
    s.ew_abs_at_target.push_back(std::abs(e.ew));
    if (std::isfinite(e.yaw_rate)) s.yaw_abs_at_target.push_back(std::abs(e.yaw_rate));
  } else {
    ++a.not_at_target;
  }
  s.ew_abs.push_back(std::abs(e.ew));
  s.error_mm.push_back(e.final_error * 1e3);
  s.converge.push_back(e.time_to_converge_s);
  s.grasp.push_back(e.time_to_grasp_s);
  s.distance_mm.push_back(e.grasp_distance * 1e3);
  s.path.push_back(e.path_length);
  s.arm_a.push_back(e.peak_accel_arm);
  s.arm_j.push_back(e.peak_jerk_arm);
  s.rank.push_back(e.synergy_rank_correlation);
  s.near.push_back(e.synergy_mean_near);
  a.peak_accel_command_max = std::max(a.peak_accel_command_max, e.peak_accel_command);
  a.peak_jerk_command_max = std::max(a.peak_jerk_command_max, e.peak_jerk_command);
  if (std::isfinite(e.synergy_max_far)) {
    a.synergy_max_far = std::isnan(a.synergy_max_far)
                            ? e.synergy_max_far
                            : std::max(a.synergy_max_far, e.synergy_max_far);
  }
  for (const SynergySample& sample : e.synergy) {
    s.pooled_synergy.push_back(sample.synergy);
    s.pooled_distance.push_back(sample.distance);
  }
}

// The paper's precision figures (gamma, e_w) over every episode and over those at the target.
void summarise_precision(const EpisodeSamples& s, Aggregate& a) {
  a.gamma_mean = mean(s.gamma);
  a.gamma_median = median(s.gamma);
  a.ew_mean = mean(s.ew);
  a.ew_abs_mean = mean(s.ew_abs);
  a.gamma_at_target_mean = mean(s.gamma_at_target);
  a.gamma_at_target_median = median(s.gamma_at_target);
  a.gamma_at_target_p90 = percentile(s.gamma_at_target, 0.9);
  a.ew_abs_at_target_mean = mean(s.ew_abs_at_target);
  a.ew_abs_at_target_median = median(s.ew_abs_at_target);
  a.ew_abs_at_target_p90 = percentile(s.ew_abs_at_target, 0.9);
  a.yaw_rate_abs_at_target_median = median(s.yaw_abs_at_target);
  a.yaw_rate_abs_at_target_p90 = percentile(s.yaw_abs_at_target, 0.9);
  a.final_error_mm_median = median(s.error_mm);
  a.final_error_mm_mean = mean(s.error_mm);
  a.final_error_mm_p90 = percentile(s.error_mm, 0.9);
}

// Lift, knock and force figures: only where the episodes ran the physical grasp.
void summarise_physical(const EpisodeSamples& s, Aggregate& a) {
  a.lift_success_rate = a.success_rate;
  a.knocked_rate = a.episodes > 0 ? static_cast<double>(s.knocked) / a.episodes : 0.0;
  const auto reflex = s.outcomes.find(to_string(Outcome::CollisionReflex));
  a.collision_reflex_rate =
      a.episodes > 0 && reflex != s.outcomes.end() ? static_cast<double>(reflex->second) / a.episodes
                                                   : 0.0;
  a.time_to_lift_s_median = median(s.lift);
  a.time_to_lift_s_p10 = percentile(s.lift, 0.1);
  a.time_to_lift_s_p90 = percentile(s.lift, 0.9);
  a.displacement_before_grasp_mm_median = median(s.displacement_mm);
  a.displacement_before_grasp_mm_p90 = percentile(s.displacement_mm, 0.9);
  a.grasp_force_n_median = median(s.force);
  a.contact_force_before_grasp_n_median = median(s.contact_force);
  a.contact_force_before_grasp_n_p90 = percentile(s.contact_force, 0.9);
  a.contact_force_before_grasp_n_max = percentile(s.contact_force, 1.0);
  if (s.with_neighbours > 0) {
    a.neighbour_disturbed_rate = static_cast<double>(s.neighbour_disturbed) / s.with_neighbours;
  }
}

}  // namespace

Aggregate aggregate(const std::vector<EpisodeResult>& episodes) {
  Aggregate a;
  a.episodes = static_cast<int>(episodes.size());
  a.physical = !episodes.empty() && std::isfinite(episodes.front().mass);
  a.peak_accel_command_max = 0.0;
  a.peak_jerk_command_max = 0.0;
  EpisodeSamples s;
  for (const EpisodeResult& e : episodes) collect(e, a, s);
  a.success_rate = a.episodes > 0 ? static_cast<double>(a.successes) / a.episodes : 0.0;
  summarise_precision(s, a);
  a.time_to_converge_s_median = median(s.converge);
  a.time_to_grasp_s_median = median(s.grasp);
  a.time_to_grasp_s_p10 = percentile(s.grasp, 0.1);
  a.time_to_grasp_s_p90 = percentile(s.grasp, 0.9);
  if (a.physical) summarise_physical(s, a);
  for (const auto& [bin, o] : s.per_size) a.per_size.push_back(o);
  if (s.per_object.size() > 1) {
    for (const auto& [kind, o] : s.per_object) a.per_object.push_back(o);
  }
  a.grasp_distance_mm_mean = mean(s.distance_mm);
  a.path_length_m_mean = mean(s.path);
  a.peak_accel_arm_median = median(s.arm_a);
  a.peak_jerk_arm_median = median(s.arm_j);
  a.synergy_rank_correlation_mean = mean(s.rank);
  a.synergy_rank_correlation_pooled = spearman(s.pooled_synergy, s.pooled_distance);
  a.synergy_mean_near = mean(s.near);
  a.outcomes.assign(s.outcomes.begin(), s.outcomes.end());
  return a;
}

namespace {

void warn_outside_the_trained_fov(const EvalConfig& config, const nn::Model& model) {
  const nn::ModelSetup& s = *model.setup;
  if (config.fov_deg < s.camera_fov_deg_min - 1e-9 || config.fov_deg > s.camera_fov_deg_max + 1e-9) {
    std::ostringstream out;
    out << config.model.string() << ": evaluating at a camera FOV of " << config.fov_deg
        << " deg, outside the " << s.camera_fov_deg_min;
    if (s.camera_fov_deg_max != s.camera_fov_deg_min) out << "-" << s.camera_fov_deg_max;
    out << " deg the model was trained with: the hand stops at another distance";
    warn(out.str());
  }
}

// Episodes handed out to worker threads, one EpisodeRunner each, results stored by index. The
// calling thread waits, reports progress and watches the cancel flag; the first exception of any
// worker stops the others and is rethrown.
class EpisodePool {
 public:
  EpisodePool(const EvalConfig& config, const EvaluateOptions& options,
              std::vector<EpisodeResult>& results)
      : config_(config), options_(options), results_(results) {}

  // Runs every episode; false when cancelled before all were done.
  bool run(EpisodeRunner& first, int threads, const sim::RobotDescription& robot,
           const std::shared_ptr<const nn::Model>& model) {
    std::vector<std::thread> workers;
    workers.reserve(static_cast<std::size_t>(threads));
    workers.emplace_back([&] { work(first); });
    for (int t = 1; t < threads; ++t) {
      workers.emplace_back([&] {
        try {
          EpisodeRunner runner(config_, robot, model);
          work(runner);
        } catch (...) {
          fail();
        }
      });
    }
    wait_and_report();
    for (std::thread& t : workers) t.join();
    if (failure_) std::rethrow_exception(failure_);
    return !(cancelled() && done_ < config_.episodes);
  }

 private:
  bool cancelled() const { return options_.cancel != nullptr && options_.cancel->load(); }

  void fail() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!failure_) failure_ = std::current_exception();
    stop_ = true;
    changed_.notify_all();
  }

  void work(EpisodeRunner& runner) {
    try {
      for (int i = next_++; i < config_.episodes && !stop_ && !cancelled(); i = next_++) {
        EpisodeOptions episode_options;
        episode_options.keep_trace = options_.keep_traces;
        if (options_.prepare_episode) {
          options_.prepare_episode(static_cast<std::uint64_t>(i), episode_options);
        }
        EpisodeResult r = runner.run(static_cast<std::uint64_t>(i), episode_options);
        std::lock_guard<std::mutex> lock(mutex_);
        results_[static_cast<std::size_t>(i)] = std::move(r);
        ++done_;
        changed_.notify_all();
      }
    } catch (...) {
      fail();
    }
  }

  void wait_and_report() {
    std::unique_lock<std::mutex> lock(mutex_);
    int reported = -1;
    while (true) {
      changed_.wait_for(lock, std::chrono::milliseconds(200));
      // On cancel the workers leave after their current episode; run() joins them.
      const bool finished = done_ >= config_.episodes || stop_ || cancelled();
      if (options_.on_progress && done_ != reported) {
        reported = done_;
        const int d = done_;
        lock.unlock();
        options_.on_progress(d, config_.episodes);
        lock.lock();
      }
      if (finished) break;
    }
  }

  const EvalConfig& config_;
  const EvaluateOptions& options_;
  std::vector<EpisodeResult>& results_;
  std::atomic<int> next_{0};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable changed_;
  int done_ = 0;
  std::exception_ptr failure_;
};

}  // namespace

Evaluation evaluate(const EvalConfig& config, const EvaluateOptions& options) {
  config.validate();
  const auto started = std::chrono::steady_clock::now();
  const sim::RobotDescription robot = sim::panda::load();
  // Read once for the whole run; every episode's controller shares it.
  const std::shared_ptr<const nn::Model> model = load_policy_model(config);
  // Fail here, in the calling thread, with the config's own message if it cannot run.
  EpisodeRunner first(config, robot, model);
  if (model && config.fov_deg > 0) warn_outside_the_trained_fov(config, *model);

  Evaluation result;
  result.config = first.config();
  result.episodes.resize(static_cast<std::size_t>(config.episodes));
  int threads = config.threads > 0 ? config.threads
                                   : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, config.episodes);
  EpisodePool pool(config, options, result.episodes);
  if (!pool.run(first, threads, robot, model)) {
    result.cancelled = true;
    return result;
  }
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
  for (const CountField& f : kCountFields) {
    // at_target and not_at_target came with version 1.0's reports; older ones read as 0.
    const bool optional = std::string_view(f.key).find("at_target") != std::string_view::npos;
    a.*f.member = optional && !j.contains(f.key) ? 0 : count(f.key);
  }
  for (const RealField& f : kRealFields) a.*f.member = real(f.key);
  a.physical = j.value("physical", false);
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
