#include "seegrasp/dagger/dagger_config.hpp"

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "seegrasp/core/comma_list.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::dagger {

namespace {

constexpr const char* kWhere = "DaggerConfig";
constexpr const char* kForms =
    "static, side, clutter, precision, dynamic:<speed m/s> (e.g. dynamic:0.05) or fov:<deg> "
    "(e.g. fov:135)";
// The Panda's Cartesian speed limit: a faster ball could not be followed, and a number beyond it
// is most likely a speed in mm/s, as they were written before version 1.
constexpr double kMaxTargetSpeed = 1.7;  // m/s

// Shortest text that reads back to the same double ("50", "12.5").
std::string number_text(double v) {
  std::ostringstream out;
  out.precision(15);
  out << v;
  return out.str();
}

double parse_number(std::string_view text, std::string_view spec, std::string_view where) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || p != end || !std::isfinite(v)) {
    throw ConfigError(std::string(where) + " = \"" + std::string(spec) +
                      "\": the number after ':' is not a finite number; expected " + kForms);
  }
  return v;
}

}  // namespace

std::string ScenarioSpec::name() const {
  if (precision) return "precision";
  switch (scenario) {
    case eval::Scenario::Side:
      return "side";
    case eval::Scenario::Dynamic:
      return "dynamic:" + number_text(target_speed);
    case eval::Scenario::StaticTable:
      return fov_deg > 0.0 ? "fov:" + number_text(fov_deg) : "static";
    case eval::Scenario::Clutter:
      return "clutter";
  }
  return "?";
}

eval::EvalConfig ScenarioSpec::apply(eval::EvalConfig base, double max_time_s) const {
  base.scenario = scenario;
  base.precision = precision;
  base.target_speed = scenario == eval::Scenario::Dynamic ? target_speed : 0.0;
  if (fov_deg > 0.0) base.fov_deg = fov_deg;
  // Unset: eval's one rule for the scenario (eval::default_max_time_s).
  if (max_time_s > 0.0) {
    base.max_time_s = max_time_s;
  } else {
    base.max_time_s.reset();
  }
  return base;
}

ScenarioSpec parse_scenario_spec(std::string_view text, std::string_view where) {
  ScenarioSpec s;
  if (text == "static") return s;
  if (text == "side") {
    s.scenario = eval::Scenario::Side;
    return s;
  }
  if (text == "clutter") {
    s.scenario = eval::Scenario::Clutter;
    return s;
  }
  if (text == "precision") {
    s.precision = true;
    return s;
  }
  const std::size_t colon = text.find(':');
  const std::string_view head = text.substr(0, colon);
  if (colon != std::string_view::npos && head == "dynamic") {
    s.scenario = eval::Scenario::Dynamic;
    s.target_speed = parse_number(text.substr(colon + 1), text, where);
    if (!(s.target_speed > 0.0 && s.target_speed <= kMaxTargetSpeed)) {
      std::ostringstream out;
      out << where << " = \"" << text << "\": expected a speed in (0, " << kMaxTargetSpeed
          << "] m/s";
      if (s.target_speed > kMaxTargetSpeed) {
        out << " (speeds are in m/s since seegrasp 1.0: dynamic:" << s.target_speed * 1e-3
            << " for " << s.target_speed << " mm/s)";
      }
      throw ConfigError(out.str());
    }
    return s;
  }
  if (colon != std::string_view::npos && head == "fov") {
    s.fov_deg = parse_number(text.substr(colon + 1), text, where);
    if (!(s.fov_deg > 0.0 && s.fov_deg < 180.0)) {
      throw ConfigError(std::string(where) + " = \"" + std::string(text) +
                        "\": expected a field of view in (0, 180) deg");
    }
    return s;
  }
  throw ConfigError(std::string(where) + " = \"" + std::string(text) + "\": expected " + kForms);
}

std::vector<ScenarioSpec> parse_scenario_list(std::string_view text, std::string_view where) {
  std::vector<ScenarioSpec> specs;
  for (const std::string_view item : comma_list(text)) {
    const ScenarioSpec s = parse_scenario_spec(item, where);
    for (const ScenarioSpec& other : specs) {
      if (other.name() == s.name()) {
        throw ConfigError(std::string(where) + " = \"" + std::string(text) + "\": \"" + s.name() +
                          "\" is listed twice");
      }
    }
    specs.push_back(s);
  }
  return specs;
}

std::string scenario_list_name(const std::vector<ScenarioSpec>& specs) {
  std::string out;
  for (const ScenarioSpec& s : specs) {
    if (!out.empty()) out += ',';
    out += s.name();
  }
  return out;
}

void RetrainConfig::validate() const {
  constexpr const char* where = "DaggerConfig.retrain";
  check::in_range(where, "epochs", epochs, 1, 1000);
  check::positive(where, "learning_rate", learning_rate);
  check::in_range(where, "lr_step_epochs", lr_step_epochs, 1, 1000000);
  if (!(lr_gamma > 0.0 && lr_gamma <= 1.0)) check::fail(where, "lr_gamma", lr_gamma, "in (0, 1]");
  check::in_range(where, "batch_size", batch_size, 1, 1 << 20);
}

std::vector<ScenarioSpec> DaggerConfig::default_rollouts() {
  return parse_scenario_list("static,precision,dynamic:0.03,dynamic:0.05,dynamic:0.08,fov:100,fov:135",
                             "DaggerConfig.rollouts");
}

std::vector<ScenarioSpec> DaggerConfig::default_evaluation() {
  return parse_scenario_list("static,side,precision,dynamic:0.05,dynamic:0.08,fov:135",
                             "DaggerConfig.evaluation");
}

void DaggerConfig::validate() const {
  if (model.empty()) check::fail(kWhere, "model", "\"\"", "the starting policy's model file");
  if (dataset.empty()) check::fail(kWhere, "dataset", "\"\"", "the starting dataset");
  if (run_dir.empty()) check::fail(kWhere, "run_dir", "\"\"", "a run folder");
  check::in_range(kWhere, "rounds", rounds, 1, 1000);
  check::in_range(kWhere, "episodes_per_round", episodes_per_round, 1, 1 << 24);
  check::in_range(kWhere, "beta", beta, 0.0, 1.0);
  if (rollouts.empty()) check::fail(kWhere, "rollouts", "none", "at least one scenario");
  if (static_cast<int>(rollouts.size()) > episodes_per_round) {
    check::fail(
        kWhere, "episodes_per_round", episodes_per_round,
        "at least one episode per rollout scenario (" + std::to_string(rollouts.size()) + ")");
  }
  check::in_range(kWhere, "max_samples_per_episode", max_samples_per_episode, 0, 1 << 24);
  if (!(valid_fraction >= 0.0 && valid_fraction < 1.0)) {
    check::fail(kWhere, "valid_fraction", valid_fraction, "a fraction in [0, 1)");
  }
  retrain.validate();
  if (evaluation.empty()) check::fail(kWhere, "evaluation", "none", "at least one scenario");
  check::in_range(kWhere, "eval_episodes", eval_episodes, 1, 1 << 24);
  if (threads < 0) check::fail(kWhere, "threads", threads, "an integer >= 0 (0 = all cores)");
  check::non_negative(kWhere, "max_time_s", max_time_s);
  if (checkpoint_every_steps < 0) {
    check::fail(kWhere, "checkpoint_every_steps", checkpoint_every_steps, "an integer >= 0");
  }
  // Every scenario must make a valid evaluation (e.g. the tilt and the side scenario).
  eval::EvalConfig probe = episode;
  probe.controller = eval::ControllerKind::Policy;
  probe.model = model;
  for (const auto* list : {&rollouts, &evaluation}) {
    for (const ScenarioSpec& s : *list) s.apply(probe, max_time_s).validate();
  }
}

std::string result_fields_json(const DaggerConfig& c) {
  nlohmann::ordered_json j;
  j["episodes_per_round"] = c.episodes_per_round;
  j["beta"] = c.beta;
  j["seed"] = c.seed;
  j["rollouts"] = scenario_list_name(c.rollouts);
  j["feed_forward"] = c.feed_forward;
  j["max_samples_per_episode"] = c.max_samples_per_episode;
  j["valid_fraction"] = c.valid_fraction;
  j["retrain"] = {{"epochs", c.retrain.epochs},
                  {"learning_rate", c.retrain.learning_rate},
                  {"lr_step_epochs", c.retrain.lr_step_epochs},
                  {"lr_gamma", c.retrain.lr_gamma},
                  {"batch_size", c.retrain.batch_size}};
  j["evaluation"] = scenario_list_name(c.evaluation);
  j["eval_episodes"] = c.eval_episodes;
  j["eval_seed"] = c.eval_seed;
  const eval::EvalConfig& e = c.episode;
  std::string objects;
  for (sim::ObjectShape::Kind kind : e.objects) {
    if (!objects.empty()) objects += ',';
    objects += sim::shape_name(kind);
  }
  j["max_time_s"] = c.max_time_s;
  j["episode"] = {
      {"latency_s", e.latency_s},
      {"tilt_deg", e.tilt_deg},
      {"align_fingers", e.align_fingers},
      {"motion", std::string(eval::motion_name(e.motion))},
      {"circle_radius_m", e.circle_radius},
      {"ball_radius_m", {e.ball_radius_min, e.ball_radius_max}},
      {"objects", objects},
      {"gripper", std::string(sim::gripper_name(e.gripper))},
      {"grasp_program",
       {e.program.grasp_force, e.program.grasp_speed, e.program.grasp_timeout_s,
        e.program.lift_height, e.program.lift_speed, e.program.hold_s, e.program.lifted_height,
        e.program.knock_distance, e.program.support_touch_force, e.program.pad_touch_force}},
      {"mass_kg", {e.mass_min, e.mass_max}},
      {"friction", {e.friction_min, e.friction_max}},
      {"closing_clearance_m", e.closing_clearance},
      {"hand_in_view", e.hand_in_view},
      {"mass_model", std::string(eval::mass_model_name(e.mass_model))},
      {"perception", e.perception.describe()},
      {"limits", e.limits.to_string()},
      {"success_position_tolerance_fraction", e.success.position_tolerance_fraction},
      {"success_width_tolerance_m", e.success.width_tolerance},
      {"success_hold_ticks", e.success.hold_ticks},
      {"success_lost_target_s", e.success.lost_target_s}};
  return j.dump(2) + "\n";
}

}  // namespace seegrasp::dagger
