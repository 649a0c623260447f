#include "seegrasp/eval/eval_config.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::eval {

namespace {

constexpr const char* kWhere = "EvalConfig";

// The baselines' iconic size when nothing else decides it: the quick preset's input.
constexpr int kDefaultImageSize = 96;

template <typename E, std::size_t N>
E parse_named(std::string_view name, std::string_view where, const E (&values)[N],
              std::string_view (*name_of)(E)) {
  std::string allowed;
  for (E v : values) {
    if (name == name_of(v)) return v;
    allowed += (allowed.empty() ? "\"" : ", \"") + std::string(name_of(v)) + "\"";
  }
  throw ConfigError(std::string(where) + " = \"" + std::string(name) + "\": expected one of " +
                    allowed);
}

}  // namespace

std::string_view scenario_name(Scenario scenario) {
  switch (scenario) {
    case Scenario::StaticTable:
      return "static";
    case Scenario::Side:
      return "side";
    case Scenario::Dynamic:
      return "dynamic";
    case Scenario::Clutter:
      return "clutter";
  }
  return "?";
}

std::string_view controller_name(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::Policy:
      return "policy";
    case ControllerKind::Expert:
      return "expert";
    case ControllerKind::Sequential:
      return "sequential";
    case ControllerKind::Ibvs:
      return "ibvs";
  }
  return "?";
}

std::string_view motion_name(Motion motion) {
  switch (motion) {
    case Motion::Line:
      return "line";
    case Motion::Circle:
      return "circle";
    case Motion::Mixed:
      return "mixed";
  }
  return "?";
}

std::string_view mass_model_name(MassModel model) {
  switch (model) {
    case MassModel::Uniform:
      return "uniform";
    case MassModel::Density:
      return "density";
  }
  return "?";
}

Scenario parse_scenario(std::string_view name, std::string_view where) {
  constexpr Scenario all[] = {Scenario::StaticTable, Scenario::Side, Scenario::Dynamic,
                              Scenario::Clutter};
  return parse_named(name, where, all, &scenario_name);
}

ControllerKind parse_controller(std::string_view name, std::string_view where) {
  constexpr ControllerKind all[] = {ControllerKind::Policy, ControllerKind::Expert,
                                    ControllerKind::Sequential, ControllerKind::Ibvs};
  return parse_named(name, where, all, &controller_name);
}

Motion parse_motion(std::string_view name, std::string_view where) {
  constexpr Motion all[] = {Motion::Line, Motion::Circle, Motion::Mixed};
  return parse_named(name, where, all, &motion_name);
}

MassModel parse_mass_model(std::string_view name, std::string_view where) {
  constexpr MassModel all[] = {MassModel::Uniform, MassModel::Density};
  return parse_named(name, where, all, &mass_model_name);
}

void ClutterConfig::validate(const char* where) const {
  if (neighbours_min < 0 || neighbours_min > 8) {
    check::fail(where, "neighbours_min", neighbours_min, "an integer in [0, 8]");
  }
  if (neighbours_max < neighbours_min || neighbours_max > 8) {
    check::fail(where, "neighbours_max", neighbours_max, "an integer in [neighbours_min, 8]");
  }
  check::positive(where, "distance_min", distance_min);
  check::in_range(where, "distance_max", distance_max, distance_min, 1.0);
  check::in_range(where, "gap_min", gap_min, 0.0, 0.5);
  check::positive(where, "size_min", size_min);
  check::in_range(where, "size_max", size_max, size_min, 0.2);
  check::positive(where, "can_height_min", can_height_min);
  check::in_range(where, "can_height_max", can_height_max, can_height_min, 0.5);
  check::positive(where, "carton_half_height_min", carton_half_height_min);
  check::in_range(where, "carton_half_height_max", carton_half_height_max, carton_half_height_min,
                  0.25);
  check::positive(where, "disturbed_distance", disturbed_distance);
}

double default_max_time_s(Scenario scenario, bool precision) {
  if (precision) return 12.0;
  return scenario == Scenario::Dynamic ? 10.0 : 8.0;
}

double EvalConfig::approach_time_s() const {
  return max_time_s ? *max_time_s : default_max_time_s(scenario, precision);
}

void EvalConfig::validate() const {
  if (episodes < 1) check::fail(kWhere, "episodes", episodes, "an integer >= 1");
  if (!(std::isfinite(fov_deg) && fov_deg >= 0 && fov_deg < 180)) {
    check::fail(kWhere, "fov_deg", fov_deg, "0 (the model's) or degrees in (0, 180)");
  }
  if (!(std::isfinite(tilt_deg) && tilt_deg >= 0 && tilt_deg < 80)) {
    check::fail(kWhere, "tilt_deg", tilt_deg, "degrees in [0, 80)");
  }
  if (tilt_deg > 0 && scenario == Scenario::Side) {
    check::fail(kWhere, "tilt_deg", tilt_deg,
                "0 in the side scenario (the ball is held in the air: there is no object plane)");
  }
  check::non_negative(kWhere, "target_speed", target_speed);
  check::positive(kWhere, "circle_radius", circle_radius);
  clutter.validate("EvalConfig.clutter");
  if (bracket_reach &&
      !(std::isfinite(*bracket_reach) && *bracket_reach >= 0.0 && *bracket_reach <= 0.3)) {
    check::fail(kWhere, "bracket_reach", *bracket_reach,
                "unset (the model's), 0 (per-object mount) or m in (0, 0.3]");
  }
  if (size_classes < 1) check::fail(kWhere, "size_classes", size_classes, "an integer >= 1");
  if (sequential_trigger) {
    if (sequential_open) {
      check::fail(kWhere, "sequential_trigger", "(set)",
                  "unset with sequential_open (the paper's baseline closes at convergence)");
    }
    sequential_trigger->validate();
  }
  check::positive(kWhere, "ball_radius_min", ball_radius_min);
  check::positive(kWhere, "ball_radius_max", ball_radius_max);
  if (ball_radius_max < ball_radius_min) {
    check::fail(kWhere, "ball_radius_max", ball_radius_max,
                ">= ball_radius_min = " + std::to_string(ball_radius_min));
  }
  if (objects.empty()) check::fail(kWhere, "objects", "{}", "at least one shape");
  program.validate();
  check::positive(kWhere, "mass_min", mass_min);
  if (!(std::isfinite(mass_max) && mass_max >= mass_min)) {
    check::fail(kWhere, "mass_max", mass_max, ">= mass_min = " + std::to_string(mass_min));
  }
  check::positive(kWhere, "friction_min", friction_min);
  if (!(std::isfinite(friction_max) && friction_max >= friction_min)) {
    check::fail(kWhere, "friction_max", friction_max,
                ">= friction_min = " + std::to_string(friction_min));
  }
  check::non_negative(kWhere, "preshape_margin", preshape_margin);
  check::non_negative(kWhere, "closing_clearance", closing_clearance);
  if (gripper == sim::WorldConfig::Gripper::Physical && tilt_deg > 0) {
    check::fail(kWhere, "tilt_deg", tilt_deg,
                "0 with the physical gripper (a ball on a slope rolls away: tilt is a geometric "
                "experiment of the virtual gripper, docs/evaluation.md)");
  }
  if (controller == ControllerKind::Policy && model.empty()) {
    check::fail(kWhere, "model", "\"\"", "a model file for the policy controller");
  }
  try {
    perception.validate();
  } catch (const ConfigError& e) {
    // Named as the field of this struct: EvalConfig.perception.detector = ...
    const std::string what = e.what();
    const std::string own = "PerceptionConfig.";
    throw ConfigError(what.rfind(own, 0) == 0 ? "EvalConfig.perception." + what.substr(own.size())
                                              : "EvalConfig.perception: " + what);
  }
  if (image_size != 0 && (image_size < 8 || image_size > 4096)) {
    check::fail(kWhere, "image_size", image_size, "0 (the default) or a side in [8, 4096] px");
  }
  if (camera_resolution != 0 && (camera_resolution < 8 || camera_resolution > 4096)) {
    check::fail(kWhere, "camera_resolution", camera_resolution,
                "0 (the input's size) or a side in [8, 4096] px");
  }
  if (max_time_s) check::positive(kWhere, "max_time_s", *max_time_s);
  check::non_negative(kWhere, "latency_s", latency_s);
  if (latency_s >= approach_time_s()) {
    check::fail(kWhere, "latency_s", latency_s, "< max_time_s");
  }
  // The feed-forward adds the ball's velocity to the expert field's command: only the
  // controllers driven by that field have one to add it to.
  if (expert_feed_forward && controller != ControllerKind::Expert &&
      controller != ControllerKind::Sequential) {
    check::fail(kWhere, "expert_feed_forward", "true",
                "false for the " + std::string(controller_name(controller)) +
                    " controller (it applies to expert and sequential)");
  }
  // The expert and a model with a yaw output turn the hand; the baselines have no yaw.
  if (turn_hand && controller != ControllerKind::Expert && controller != ControllerKind::Policy) {
    check::fail(kWhere, "turn_hand", "true",
                "false for the " + std::string(controller_name(controller)) +
                    " controller (the expert and a policy with a yaw output turn the hand)");
  }
  limits.validate();
  ibvs.validate();
  success.validate();
  if (threads < 0) check::fail(kWhere, "threads", threads, "an integer >= 0 (0 = all cores)");
}

EvalConfig resolve_fov(const EvalConfig& config, const nn::ModelSetup* setup) {
  config.validate();
  EvalConfig out = config;
  if (out.fov_deg == 0.0) {
    out.fov_deg =
        setup ? 0.5 * (setup->camera_fov_deg_min + setup->camera_fov_deg_max)
              : expert::GeneratorConfig{}.world.camera.fov_deg;  // the generator's camera
  }
  return out;
}

EvalConfig resolve_model_cell(const EvalConfig& config, const nn::ModelSetup* setup) {
  EvalConfig out = resolve_fov(config, setup);
  if (!out.bracket_reach) {
    if (setup && setup->bracket()) {
      out.bracket_reach = setup->bracket_reach;
      out.size_classes = setup->size_classes;
      out.size_class_range = {setup->size_min, setup->size_max};
    } else {
      out.bracket_reach = 0.0;
    }
  }
  return out;
}

expert::GeneratorConfig sampling_config(const EvalConfig& config, int image_size,
                                        const nn::ModelSetup* setup) {
  const EvalConfig resolved = resolve_model_cell(config, setup);
  expert::GeneratorConfig g;  // the training defaults: rings, heights, ball box, label limits
  const int side = image_size > 0 ? image_size : kDefaultImageSize;
  g.image = {.size = side, .channels = 1};
  g.world.camera.resolution = config.camera_resolution > 0 ? config.camera_resolution : side;
  g.world.camera.fov_deg = resolved.fov_deg;
  g.world.hand_in_view = config.hand_in_view;
  g.noise = vision::DetectionNoiseConfig::none();
  g.recovery.fraction = 0.0;  // episodes start on the rings, as the paper's experiments do
  g.field.funnel_slope = config.funnel_slope;
  g.object.shapes = config.objects;
  g.object.radius_min = config.ball_radius_min;
  g.object.radius_max = config.ball_radius_max;
  g.bracket_reach = *resolved.bracket_reach;
  g.size_classes = resolved.size_classes;
  g.size_class_range = resolved.size_class_range;
  if (setup) {
    // What the model was trained for: its width output's opening and its target disc.
    setup->validate();
    g.gripper_max_width = setup->gripper_max_width;
    g.world.target.radius_fraction = setup->target_radius_fraction;
    if (setup->per_camera_target()) {
      // The disc this camera sees of the object at the model's one grasp distance.
      g.world.target = vision::target_for_camera(g.world.target, setup->target_reference_fov_deg,
                                                 resolved.fov_deg);
    }
    if (!(g.gripper_max_width > 2.0 * config.ball_radius_max)) {
      std::ostringstream rule;
      rule << "a radius below " << 0.5 * g.gripper_max_width
           << " m: objects must fit between the fingers of the model's gripper_max_width = "
           << g.gripper_max_width << " m";
      check::fail(kWhere, "ball_radius_max", config.ball_radius_max, rule.str());
    }
  }
  // Otherwise refused by g.validate() below if the widest object would not fit the hand (never
  // clamped).
  if (config.scenario == Scenario::Side) {
    // Paper §5.2.2: the hand looks horizontally (along base +y) at an object held in the air to
    // the robot's left, on a pedestal. Looking forward (+x) instead, the Panda with a horizontal
    // hand reaches the start poses but often meets its joint limits on the way in (the
    // generator's own expert ended within R / 4 in about half of 32 tries, against 32 of 32
    // sideways). The fingers close horizontally (image down = base +x), so the lower one does not
    // meet the pedestal.
    g.approach_axis = Eigen::Vector3d(0.0, 1.0, 0.0);
    g.image_down_hint = Eigen::Vector3d(1.0, 0.0, 0.0);
    g.object.on_table = false;
    g.object.position_min = Eigen::Vector3d(0.35, 0.45, 0.30);
    g.object.position_max = Eigen::Vector3d(0.50, 0.60, 0.45);
  }
  g.validate();
  return g;
}

void GraspProgram::validate() const {
  constexpr const char* where = "GraspProgram";
  check::positive(where, "grasp_force", grasp_force);
  check::positive(where, "grasp_speed", grasp_speed);
  check::positive(where, "grasp_timeout_s", grasp_timeout_s);
  check::positive(where, "lift_height", lift_height);
  check::positive(where, "lift_speed", lift_speed);
  check::non_negative(where, "hold_s", hold_s);
  check::in_range(where, "lifted_height", lifted_height, 1e-6, lift_height);
  check::positive(where, "knock_distance", knock_distance);
  check::positive(where, "support_touch_force", support_touch_force);
  check::positive(where, "pad_touch_force", pad_touch_force);
  if (collision_reflex_force) {
    check::positive(where, "collision_reflex_force", *collision_reflex_force);
  }
}

std::uint64_t start_stream_seed(std::uint64_t seed) {
  // "eval-sta": any fixed odd mix would do; it only has to differ from the identity that
  // `seegrasp generate --seed` uses.
  std::uint64_t state = seed ^ 0x6576616c2d737461ULL;
  return splitmix64(state);
}

}  // namespace seegrasp::eval
