#include "seegrasp/expert/generator_config.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/object_renderer.hpp"

namespace seegrasp::expert {

std::string_view expert_mode_name(ExpertMode mode) {
  return mode == ExpertMode::Consistent ? "consistent" : "paper-literal";
}

ExpertMode parse_expert_mode(std::string_view name, std::string_view where) {
  if (name == "consistent") return ExpertMode::Consistent;
  if (name == "paper-literal") return ExpertMode::PaperLiteral;
  std::ostringstream out;
  out << where << " = \"" << name << "\": expected \"consistent\" or \"paper-literal\"";
  throw ConfigError(out.str());
}

namespace {

void check_vector(std::string_view where, std::string_view field, const Eigen::Vector3d& v) {
  if (!v.allFinite()) {
    std::ostringstream value;
    value << "(" << v.transpose() << ")";
    check::fail(where, field, value.str(), "finite coordinates");
  }
}

void check_direction(std::string_view where, std::string_view field, const Eigen::Vector3d& v) {
  check_vector(where, field, v);
  if (v.norm() < 1e-9) check::fail(where, field, "(0 0 0)", "a non-zero direction");
}

// Re-throws a nested struct's ConfigError with the enclosing path in front, so the message names
// "GeneratorConfig.world.camera.fov_deg" rather than "CameraConfig.fov_deg".
template <typename F>
void nested(std::string_view path, F&& validate) {
  try {
    validate();
  } catch (const ConfigError& e) {
    throw ConfigError(std::string(path) + ": " + e.what());
  }
}

}  // namespace

void StartRingsConfig::validate() const {
  constexpr const char* where = "StartRingsConfig";
  if (radii.empty()) check::fail(where, "radii", "[]", "at least one ring radius (m)");
  for (std::size_t i = 0; i < radii.size(); ++i) {
    check::non_negative(where, "radii[" + std::to_string(i) + "]", radii[i]);
  }
  if (angles < 1) check::fail(where, "angles", angles, "an integer >= 1");
  check::in_range(where, "angle_jitter", angle_jitter, 0.0, 1.0);
  check::non_negative(where, "radius_jitter", radius_jitter);
  check::non_negative(where, "height_min", height_min);
  check::finite(where, "height_max", height_max);
  if (height_max < height_min) {
    check::fail(where, "height_max", height_max, ">= height_min = " + std::to_string(height_min));
  }
}

void RecoveryStartsConfig::validate() const {
  constexpr const char* where = "RecoveryStartsConfig";
  check::in_range(where, "fraction", fraction, 0.0, 1.0);
  check::finite(where, "height_min", height_min);
  if (!(height_min > -0.6)) {
    check::fail(where, "height_min", height_min, "> -0.6 (in grasp distances)");
  }
  check::finite(where, "height_max", height_max);
  if (height_max < height_min) {
    check::fail(where, "height_max", height_max, ">= height_min = " + std::to_string(height_min));
  }
  check::non_negative(where, "radius_max", radius_max);
}

void ObjectSamplingConfig::validate() const {
  constexpr const char* where = "ObjectSamplingConfig";
  if (shapes.empty()) check::fail(where, "shapes", "{}", "at least one shape");
  check::positive(where, "radius_min", radius_min);
  check::positive(where, "radius_max", radius_max);
  if (radius_max < radius_min) {
    check::fail(where, "radius_max", radius_max,
                ">= radius_min = " + std::to_string(radius_min) + " m");
  }
  check_vector(where, "position_min", position_min);
  check_vector(where, "position_max", position_max);
  const int dims = on_table ? 2 : 3;
  for (int k = 0; k < dims; ++k) {
    if (position_max[k] < position_min[k]) {
      check::fail(where, std::string("position_max.") + "xyz"[k], position_max[k],
                  ">= position_min." + std::string(1, "xyz"[k]) + " = " +
                      std::to_string(position_min[k]) + " m");
    }
  }
  nested("ObjectSamplingConfig.table", [&] { table.validate(); });
}

void GeneratorConfig::validate() const {
  constexpr const char* where = "GeneratorConfig";
  nested("GeneratorConfig.field", [&] { field.validate(); });
  check::positive(where, "paper_literal_duration", paper_literal_duration);
  nested("GeneratorConfig.rings", [&] { rings.validate(); });
  nested("GeneratorConfig.recovery", [&] { recovery.validate(); });
  nested("GeneratorConfig.object", [&] { object.validate(); });
  check_direction(where, "approach_axis", approach_axis);
  check_direction(where, "image_down_hint", image_down_hint);
  if (approach_axis.normalized().cross(image_down_hint.normalized()).norm() < 1e-6) {
    check::fail(where, "image_down_hint", "parallel to approach_axis",
                "a direction across the approach axis");
  }
  nested("GeneratorConfig.world", [&] { world.validate(); });
  if (fov_drawn()) {
    const double lo = fov_range_deg[0], hi = fov_range_deg[1];
    if (!(std::isfinite(lo) && lo >= 20.0 && lo <= 170.0)) {
      check::fail(where, "fov_range_deg[0]", lo, "{0, 0} (fixed) or degrees in [20, 170]");
    }
    if (!(std::isfinite(hi) && hi >= lo && hi <= 170.0)) {
      check::fail(where, "fov_range_deg[1]", hi,
                  "degrees in [fov_range_deg[0] = " + std::to_string(lo) + ", 170]");
    }
  }
  if (per_camera_target) {
    for (const double fov : {fov_drawn() ? fov_range_deg[0] : world.camera.fov_deg,
                             fov_drawn() ? fov_range_deg[1] : world.camera.fov_deg}) {
      nested("GeneratorConfig.per_camera_target", [&] { (void)target_at(fov); });
    }
  }
  if (!(std::isfinite(bracket_reach) && bracket_reach >= 0.0 && bracket_reach <= 0.3)) {
    check::fail(where, "bracket_reach", bracket_reach, "0 (adjustable mount) or m in (0, 0.3]");
  }
  if (bracket() && per_camera_target) {
    check::fail(where, "bracket_reach", bracket_reach,
                "0 with per_camera_target (its targets keep one distance per lens already)");
  }
  if (size_classes < 1) check::fail(where, "size_classes", size_classes, "an integer >= 1");
  if (!(size_class_range[0] == 0.0 && size_class_range[1] == 0.0)) {
    check::positive(where, "size_class_range[0]", size_class_range[0]);
    if (!(std::isfinite(size_class_range[1]) && size_class_range[1] >= size_class_range[0])) {
      check::fail(where, "size_class_range[1]", size_class_range[1],
                  ">= size_class_range[0] = " + std::to_string(size_class_range[0]) + " m");
    }
  }
  nested("GeneratorConfig.image", [&] { image.validate(); });
  nested("GeneratorConfig.noise", [&] { noise.validate(); });
  check::positive(where, "velocity_limit", velocity_limit);
  hand_turn.validate();
  if (turn_hand && image.shape != vision::IconicShape::Ellipse) {
    check::fail(where, "image.shape", vision::iconic_shape_name(image.shape),
                "ellipse with turn_hand (a disc does not show the grasp axis the yaw label "
                "turns to)");
  }
  if (!(yaw_rate_limit >= hand_turn.max_rate && yaw_rate_limit <= 10.0)) {
    check::fail(where, "yaw_rate_limit", yaw_rate_limit,
                ">= hand_turn.max_rate = " + std::to_string(hand_turn.max_rate) +
                    " rad/s (the labels' range holds every rate the expert commands) and <= 10");
  }
  // Every velocity component of the field is at most its speed, which is at most max_speed: a
  // limit below it would clip labels of the consistent expert.
  if (velocity_limit < field.max_speed) {
    check::fail(where, "velocity_limit", velocity_limit,
                ">= field.max_speed = " + std::to_string(field.max_speed) + " m/s");
  }
  check::positive(where, "gripper_max_width", gripper_max_width);
  check::non_negative(where, "grasp_margin", grasp_margin);
  if (2.0 * object.radius_max + 2.0 * grasp_margin > gripper_max_width + 1e-12) {
    std::ostringstream rule;
    rule << ">= 2 * (object.radius_max + grasp_margin) = "
         << 2.0 * (object.radius_max + grasp_margin)
         << " m: the widest object must fit between the open pads with the margin (lower "
            "object.radius_max; it is never clamped)";
    check::fail(where, "gripper_max_width", gripper_max_width, rule.str());
  }
  check::positive(where, "goal_tolerance", goal_tolerance);
  if (goal_ticks < 1) check::fail(where, "goal_ticks", goal_ticks, "an integer >= 1");
  if (max_ticks < goal_ticks) {
    check::fail(where, "max_ticks", max_ticks, ">= goal_ticks = " + std::to_string(goal_ticks));
  }
  if (!(std::isfinite(start_view_margin) && start_view_margin >= 0 && start_view_margin < 0.25)) {
    check::fail(where, "start_view_margin", start_view_margin, "a fraction in [0, 0.25)");
  }
  if (!(std::isfinite(start_visible_min) && start_visible_min >= 0 && start_visible_min <= 1)) {
    check::fail(where, "start_visible_min", start_visible_min, "a fraction in [0, 1]");
  }
  if (max_start_attempts < 1) {
    check::fail(where, "max_start_attempts", max_start_attempts, "an integer >= 1");
  }
}

vision::TargetImageConfig GeneratorConfig::target_at(double fov_deg) const {
  if (!per_camera_target) return world.target;
  return vision::target_for_camera(world.target, world.camera.fov_deg, fov_deg);
}

namespace {

std::array<double, 2> class_range(const GeneratorConfig& g) {
  if (g.size_class_range[0] == 0.0 && g.size_class_range[1] == 0.0) {
    return {g.object.radius_min, g.object.radius_max};
  }
  return g.size_class_range;
}

}  // namespace

int GeneratorConfig::size_class(double size) const {
  const auto [lo, hi] = class_range(*this);
  if (!(hi > lo)) return 0;
  const int c = static_cast<int>(std::floor((size - lo) / (hi - lo) * size_classes));
  return std::clamp(c, 0, size_classes - 1);
}

double GeneratorConfig::class_middle(int size_class) const {
  const auto [lo, hi] = class_range(*this);
  return lo + (size_class + 0.5) * (hi - lo) / size_classes;
}

vision::TargetImageConfig GeneratorConfig::target_for(const sim::ObjectShape& shape, double size,
                                                      const Eigen::Matrix3d& camera_R_object,
                                                      double fov_deg) const {
  if (!bracket()) return target_at(fov_deg);
  sim::ObjectShape nominal = shape;
  nominal.half_extents *= class_middle(size_class(size)) / size;
  return sim::target_at_distance(nominal, camera_R_object, fov_deg, bracket_reach);
}

std::array<double, 4> GeneratorConfig::action_min() const {
  return {-velocity_limit, -velocity_limit, -velocity_limit, 0.0};
}

std::array<double, 4> GeneratorConfig::action_max() const {
  return {velocity_limit, velocity_limit, velocity_limit, 1.0};
}

namespace {

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The parts of env_args, one per configuration struct, each with its units in the keys.

nlohmann::json field_json(const ExpertFieldConfig& f) {
  return {{"reference_radius_m", f.reference_radius},
          {"deceleration_m_s2", f.deceleration},
          {"final_gain_1_s", f.final_gain},
          {"max_speed_m_s", f.max_speed},
          {"close_time_s", f.close_time},
          {"close_end_distance_m", f.close_end_distance},
          {"funnel_slope", f.funnel_slope}};
}

nlohmann::json rings_json(const StartRingsConfig& r) {
  return {{"radii_m", r.radii},
          {"angles", r.angles},
          {"angle_jitter", r.angle_jitter},
          {"radius_jitter_m", r.radius_jitter},
          {"height_min_m", r.height_min},
          {"height_max_m", r.height_max}};
}

nlohmann::json recovery_json(const RecoveryStartsConfig& r) {
  return {{"fraction", r.fraction},
          {"height_min_grasp_distances", r.height_min},
          {"height_max_grasp_distances", r.height_max},
          {"radius_max_grasp_distances", r.radius_max}};
}

nlohmann::json object_json(const ObjectSamplingConfig& o) {
  std::vector<std::string> shapes;
  for (const sim::ObjectShape::Kind k : o.shapes) shapes.emplace_back(sim::shape_name(k));
  return {{"shapes", shapes},
          {"radius_min_m", o.radius_min},
          {"radius_max_m", o.radius_max},
          {"position_min_m", vec(o.position_min)},
          {"position_max_m", vec(o.position_max)},
          {"on_table", o.on_table},
          {"table",
           {{"pivot_m", vec(o.table.pivot)},
            {"tilt_deg", o.table.tilt_deg},
            {"tilt_azimuth_deg", o.table.tilt_azimuth_deg}}}};
}

nlohmann::json world_json(const sim::WorldConfig& w) {
  return {{"camera_link", w.camera_link},
          {"tcp_link", w.tcp_link},
          {"finger_joint", w.finger_joint},
          {"physics_rate_hz", w.physics_rate_hz},
          {"substeps_per_tick", w.substeps_per_tick},
          {"control_period_s", w.substeps_per_tick / w.physics_rate_hz},
          {"solver_iterations", w.solver_iterations},
          {"gravity_m_s2", w.gravity},
          {"gravity_compensation", w.gravity_compensation},
          {"camera", {{"fov_deg", w.camera.fov_deg}, {"resolution_px", w.camera.resolution}}},
          {"controller",
           {{"singular_value_threshold", w.controller.singular_value_threshold},
            {"max_damping", w.controller.max_damping},
            {"velocity_limit_scale", w.controller.velocity_limit_scale},
            {"position_margin", w.controller.position_margin},
            {"orientation_gain", w.controller.orientation_gain}}},
          {"target", {{"radius_fraction", w.target.radius_fraction}}},
          {"hand_in_view", w.hand_in_view}};
}

nlohmann::json labels_json(const GeneratorConfig& c) {
  const auto lo = c.action_min(), hi = c.action_max();
  return {{"names", {"vx", "vy", "vz", "width"}},
          {"action_min", lo},
          {"action_max", hi},
          {"velocity_limit_m_s", c.velocity_limit},
          {"width",
           "normalised opening n: 1 = open at gripper_max_width, 0 = closed to the object width "
           "2 * ball_radius; width_m = 2 R + n (gripper_max_width - 2 R)"}};
}

}  // namespace

std::string to_json(const GeneratorConfig& c, std::uint64_t seed) {
  using nlohmann::json;
  // nlohmann's default object is sorted by key, so the text is deterministic.
  json out;
  out["generator"] = "seegrasp expert";
  out["seed"] = seed;
  out["mode"] = std::string(expert_mode_name(c.mode));
  out["field"] = field_json(c.field);
  out["paper_literal_duration_s"] = c.paper_literal_duration;
  out["rings"] = rings_json(c.rings);
  out["recovery"] = recovery_json(c.recovery);
  out["object"] = object_json(c.object);
  out["approach_axis"] = vec(c.approach_axis);
  out["image_down_hint"] = vec(c.image_down_hint);
  out["world"] = world_json(c.world);
  out["image"] = {{"size_px", c.image.size},
                  {"channels", c.image.channels},
                  {"min_radius_px", c.image.min_radius_px}};
  if (c.image.shape != vision::IconicShape::Disc) {
    out["image"]["shape"] = vision::iconic_shape_name(c.image.shape);
    out["image"]["min_elongation"] = c.image.min_elongation;
  }
  if (c.turn_hand) {
    out["turn_hand"] = {{"max_rate_rad_s", c.hand_turn.max_rate},
                        {"knee_rad", c.hand_turn.knee},
                        {"aligned_rad", c.hand_turn.aligned},
                        {"hold_within_m", c.hand_turn.hold_within}};
  }
  out["noise"] = nlohmann::json::object();
  for (const auto& [name, value] : vision::noise_fields(c.noise)) out["noise"][name] = value;
  out["labels"] = labels_json(c);
  if (c.turn_hand) out["labels"]["yaw_rate_limit_rad_s"] = c.yaw_rate_limit;
  if (c.fov_drawn()) out["fov_range_deg"] = {c.fov_range_deg[0], c.fov_range_deg[1]};
  if (c.per_camera_target) out["per_camera_target"] = true;
  if (c.bracket()) {
    out["bracket_reach_m"] = c.bracket_reach;
    out["size_classes"] = c.size_classes;
  }
  out["gripper_max_width_m"] = c.gripper_max_width;
  out["grasp_margin_m"] = c.grasp_margin;
  out["goal_tolerance_m"] = c.goal_tolerance;
  out["goal_ticks"] = c.goal_ticks;
  out["max_ticks"] = c.max_ticks;
  out["start_view_margin"] = c.start_view_margin;
  if (c.world.hand_in_view) out["start_visible_min"] = c.start_visible_min;
  out["max_start_attempts"] = c.max_start_attempts;
  return out.dump();
}

}  // namespace seegrasp::expert
