#include "seegrasp/sim/appearance.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

void AppearanceConfig::validate() const {
  constexpr const char* where = "AppearanceConfig";
  if (!(std::isfinite(target_hue_deg) && target_hue_deg >= 0 && target_hue_deg < 360)) {
    check::fail(where, "target_hue_deg", target_hue_deg, "degrees in [0, 360)");
  }
  check::in_range(where, "target_hue_jitter_deg", target_hue_jitter_deg, 0.0, 30.0);
  check::in_range(where, "target_saturation_min", target_saturation_min, 1e-3, 1.0);
  check::in_range(where, "target_saturation_max", target_saturation_max, target_saturation_min,
                  1.0);
  check::in_range(where, "target_value_min", target_value_min, 1e-3, 1.0);
  check::in_range(where, "target_value_max", target_value_max, target_value_min, 1.0);
  check::in_range(where, "target_specular_max", target_specular_max, 0.0, 1.0);
  if (!(std::isfinite(target_mottle_max) && target_mottle_max >= 0 && target_mottle_max < 1)) {
    check::fail(where, "target_mottle_max", target_mottle_max, "a fraction in [0, 1)");
  }
  if (distractors_min < 0 || distractors_min > 8) {
    check::fail(where, "distractors_min", distractors_min, "an integer in [0, 8]");
  }
  if (distractors_max < distractors_min || distractors_max > 8) {
    check::fail(where, "distractors_max", distractors_max, "an integer in [distractors_min, 8]");
  }
  check::in_range(where, "distractor_hue_gap_deg", distractor_hue_gap_deg, 0.0, 150.0);
  check::positive(where, "distractor_distance_min", distractor_distance_min);
  check::in_range(where, "distractor_distance_max", distractor_distance_max,
                  distractor_distance_min, 10.0);
  check::positive(where, "distractor_size_min", distractor_size_min);
  check::in_range(where, "distractor_size_max", distractor_size_max, distractor_size_min, 1.0);
  sensor.validate();
}

cv::Vec3d albedo_from_hsv(double hue_deg, double saturation, double value) {
  // HSV -> sRGB (the standard hexcone), then each channel to linear light.
  const double h = std::fmod(std::fmod(hue_deg, 360.0) + 360.0, 360.0) / 60.0;
  const double c = value * saturation;
  const double x = c * (1.0 - std::abs(std::fmod(h, 2.0) - 1.0));
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(h) % 6) {
    case 0:
      r = c, g = x;
      break;
    case 1:
      r = x, g = c;
      break;
    case 2:
      g = c, b = x;
      break;
    case 3:
      g = x, b = c;
      break;
    case 4:
      r = x, b = c;
      break;
    default:
      r = c, b = x;
      break;
  }
  const double m = value - c;
  return {srgb_decode(r + m), srgb_decode(g + m), srgb_decode(b + m)};
}

namespace {

struct Surface {
  double hue, saturation, value;
  TableLook::Pattern pattern;
  double scale, contrast, specular;
};

// Tables people put things on: woods, laminates, stone, cloth; all far less saturated than the
// target, so that an HSV range for the target leaves them out.
constexpr std::array<Surface, 7> kTables = {{
    {32, 0.30, 0.72, TableLook::Pattern::Grain, 0.012, 0.22, 0.05},   // light wood (the default)
    {24, 0.35, 0.42, TableLook::Pattern::Grain, 0.010, 0.25, 0.08},   // dark wood
    {0, 0.02, 0.62, TableLook::Pattern::Noise, 0.008, 0.10, 0.10},    // grey laminate
    {40, 0.05, 0.88, TableLook::Pattern::Noise, 0.020, 0.06, 0.15},   // white stone
    {210, 0.15, 0.50, TableLook::Pattern::Noise, 0.004, 0.15, 0.02},  // blue-grey cloth
    {140, 0.30, 0.36, TableLook::Pattern::Noise, 0.003, 0.12, 0.0},   // green felt
    {0, 0.0, 0.55, TableLook::Pattern::Checker, 0.05, 0.45, 0.05},    // tiles
}};

// The default light: 60 deg above the table, from the robot's front left.
constexpr double kLightElevationDeg = 60.0, kLightAzimuthDeg = 150.0;

Eigen::Vector3d light_direction(double elevation_deg, double azimuth_deg) {
  const double e = elevation_deg * std::numbers::pi / 180.0,
               a = azimuth_deg * std::numbers::pi / 180.0;
  return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

// A distractor's colour: any hue at least `gap` from the target's (or achromatic).
cv::Vec3d distractor_albedo(const AppearanceConfig& c, double target_hue, Rng& rng) {
  if (rng.uniform() < 0.25) return albedo_from_hsv(0.0, 0.0, rng.uniform(0.1, 0.95));
  const double span = 360.0 - 2.0 * c.distractor_hue_gap_deg;
  const double hue = target_hue + c.distractor_hue_gap_deg + rng.uniform() * span;
  return albedo_from_hsv(hue, rng.uniform(0.45, 0.95), rng.uniform(0.35, 0.9));
}

// A distractor's colour, gloss and mottling.
Material distractor_material(const AppearanceConfig& c, double target_hue, Rng& rng) {
  Material m;
  m.albedo = distractor_albedo(c, target_hue, rng);
  m.specular = rng.uniform(0.0, 0.4);
  m.shininess = rng.uniform(10.0, 60.0);
  m.mottle = rng.uniform(0.0, 0.1);
  return m;
}

// The target ball: its colour around the configured hue, its gloss and mottling drawn.
VisibleBody draw_target(const AppearanceConfig& c, double hue, const Eigen::Vector3d& position,
                        double radius, Rng& rng) {
  VisibleBody target;
  target.shape = VisibleBody::Shape::Sphere;
  target.half_extents.setConstant(radius);
  target.base_T_body.translation() = position;
  target.material.albedo =
      albedo_from_hsv(hue, rng.uniform(c.target_saturation_min, c.target_saturation_max),
                      rng.uniform(c.target_value_min, c.target_value_max));
  target.material.specular = rng.uniform(0.0, c.target_specular_max);
  target.material.shininess = rng.uniform(20.0, 80.0);
  target.material.mottle = rng.uniform(0.0, c.target_mottle_max);
  target.material.mottle_scale = rng.uniform(0.004, 0.012);
  return target;
}

TableLook draw_table_look(const AppearanceConfig& c, Rng& rng) {
  const Surface& s = c.vary_table ? kTables[rng.below(kTables.size())] : kTables[0];
  TableLook look;
  look.material.albedo = albedo_from_hsv(s.hue, s.saturation, s.value);
  look.material.specular = s.specular;
  look.pattern = s.pattern;
  look.pattern_scale = s.scale;
  look.pattern_contrast = s.contrast;
  return look;
}

void draw_light_and_sensor(const AppearanceConfig& c, Rng& rng, ColorScene& scene) {
  scene.light.base_to_light = light_direction(kLightElevationDeg, kLightAzimuthDeg);
  scene.sensor = c.sensor;
  if (c.vary_lighting) {
    scene.light.base_to_light = light_direction(rng.uniform(30.0, 85.0), rng.uniform(0.0, 360.0));
    scene.light.intensity = rng.uniform(0.5, 1.3);
    scene.light.ambient = rng.uniform(0.12, 0.4);
    scene.sensor.exposure_ev = rng.uniform(-0.7, 0.7);
  }
  if (c.vary_sensor) {
    const double k = std::exp2(rng.uniform(-1.0, 1.0));
    scene.sensor.shot_noise = std::min(0.1, c.sensor.shot_noise * k);
    scene.sensor.read_noise = std::min(0.2, c.sensor.read_noise * k);
    scene.sensor.blur_px = rng.uniform(0.2, 1.0);
    scene.sensor.motion_blur_px = rng.uniform(0.0, 1.5);
    scene.sensor.motion_blur_angle_deg = rng.uniform(0.0, 180.0);
  }
}

// A distractor's shape, size, colour and turn about the table's normal (not yet placed).
VisibleBody draw_distractor(const AppearanceConfig& c, double target_hue, const TableAxes& t,
                            Rng& rng) {
  VisibleBody d;
  d.shape = static_cast<VisibleBody::Shape>(rng.below(4));
  d.half_extents = Eigen::Vector3d(rng.uniform(c.distractor_size_min, c.distractor_size_max),
                                   rng.uniform(c.distractor_size_min, c.distractor_size_max),
                                   rng.uniform(c.distractor_size_min, c.distractor_size_max));
  if (d.shape == VisibleBody::Shape::Sphere) d.half_extents.setConstant(d.half_extents.x());
  if (d.shape == VisibleBody::Shape::Cylinder) d.half_extents.y() = d.half_extents.x();
  d.material = distractor_material(c, target_hue, rng);
  // Upright on the table (its z along the normal), turned about it.
  const double yaw = rng.uniform(0.0, 2.0 * std::numbers::pi);
  Eigen::Matrix3d r;
  r.col(2) = t.n;
  r.col(0) = std::cos(yaw) * t.u + std::sin(yaw) * t.v;
  r.col(1) = t.n.cross(r.col(0));
  d.base_T_body.linear() = r;
  return d;
}

// Up to 30 draws of a spot around the target's contact point clear of the target and of the
// distractors placed so far; false if none was clear.
bool place_distractor(const AppearanceConfig& c, const ColorScene& scene, const TableAxes& t,
                      const Eigen::Vector3d& contact, double target_radius, Rng& rng,
                      VisibleBody& d) {
  const double reach = d.bounding_radius();
  bool placed = false;
  for (int attempt = 0; attempt < 30 && !placed; ++attempt) {
    const double angle = rng.uniform(0.0, 2.0 * std::numbers::pi);
    const double distance =
        std::max(rng.uniform(c.distractor_distance_min, c.distractor_distance_max),
                 target_radius + reach + 0.01);
    const Eigen::Vector3d at = contact +
                               distance * (std::cos(angle) * t.u + std::sin(angle) * t.v) +
                               d.half_extents.z() * t.n;
    placed = true;
    for (std::size_t k = 1; k < scene.bodies.size(); ++k) {
      const VisibleBody& o = scene.bodies[k];
      if ((o.base_T_body.translation() - at).norm() < o.bounding_radius() + reach + 0.005) {
        placed = false;
      }
    }
    if (placed) d.base_T_body.translation() = at;
  }
  return placed;
}

// Distractors on the table around the target, not overlapping it or each other.
void add_distractors(const AppearanceConfig& c, const TableConfig& table, double target_hue,
                     const Eigen::Vector3d& target_position, double target_radius, Rng& rng,
                     ColorScene& scene) {
  const int count = c.distractors_min + static_cast<int>(rng.below(static_cast<std::uint64_t>(
                                            c.distractors_max - c.distractors_min + 1)));
  const TableAxes t = table_axes(table);
  // The target's contact point with the table.
  const Eigen::Vector3d contact = target_position - t.n * table.signed_distance(target_position);
  for (int i = 0; i < count; ++i) {
    VisibleBody d = draw_distractor(c, target_hue, t, rng);
    if (place_distractor(c, scene, t, contact, target_radius, rng, d)) scene.bodies.push_back(d);
  }
}

}  // namespace

ColorScene draw_appearance(const AppearanceConfig& c, const TableConfig& table,
                           const Eigen::Vector3d& target_position, double target_radius, Rng& rng) {
  c.validate();
  table.validate();
  check::positive("draw_appearance", "target_radius", target_radius);
  if (!target_position.allFinite()) {
    throw ConfigError("draw_appearance: target_position is not finite: expected metres");
  }
  // The draws' order is part of every seeded scene: keep it.
  ColorScene scene;
  scene.table = table;
  scene.texture_seed = rng.next_u64();
  const double hue =
      c.target_hue_deg + rng.uniform(-c.target_hue_jitter_deg, c.target_hue_jitter_deg);
  scene.bodies.push_back(draw_target(c, hue, target_position, target_radius, rng));
  scene.table_look = draw_table_look(c, rng);
  draw_light_and_sensor(c, rng, scene);
  add_distractors(c, table, hue, target_position, target_radius, rng, scene);
  scene.validate();
  return scene;
}

vision::HsvRange target_hsv_range(const AppearanceConfig& c) {
  c.validate();
  // Every colour the target's pixels can take: hue spread x saturation and value extremes x
  // brightness from ambient-only shade to fully lit and overexposed (clipped, as a sensor clips).
  const double lo = c.vary_lighting ? 0.12 * std::exp2(-0.7) : 0.3;
  const double hi = c.vary_lighting ? (0.4 + 1.3) * std::exp2(0.7) : 0.3 + 0.9;
  std::vector<cv::Vec3b> samples;
  for (int h = 0; h <= 4; ++h) {
    const double hue = c.target_hue_deg + c.target_hue_jitter_deg * (h / 2.0 - 1.0);
    for (double s : {c.target_saturation_min, c.target_saturation_max}) {
      for (double v : {c.target_value_min, c.target_value_max}) {
        const cv::Vec3d albedo = albedo_from_hsv(hue, s, v);
        for (int b = 0; b <= 8; ++b) {
          const double gain = lo * std::pow(hi / lo, b / 8.0);
          cv::Vec3b px;
          for (int k = 0; k < 3; ++k) {
            px[2 - k] =
                static_cast<std::uint8_t>(std::lround(255.0 * srgb_encode(albedo[k] * gain)));
          }
          samples.push_back(px);
        }
      }
    }
  }
  cv::Mat bgr(1, static_cast<int>(samples.size()), CV_8UC3, samples.data());
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  const double centre = c.target_hue_deg / 2.0;  // OpenCV's hue units
  double dmin = 0, dmax = 0;
  int smin = 255, vmin = 255;
  for (int i = 0; i < hsv.cols; ++i) {
    const cv::Vec3b p = hsv.at<cv::Vec3b>(0, i);
    double d = p[0] - centre;
    if (d > 90) d -= 180;
    if (d < -90) d += 180;
    dmin = std::min(dmin, d), dmax = std::max(dmax, d);
    smin = std::min<int>(smin, p[1]);
    vmin = std::min<int>(vmin, p[2]);
  }
  // Margins for sensor noise: 5 hue units (10 deg), saturation x 0.7, value x 0.6.
  const auto wrap = [](double h) { return ((static_cast<int>(std::lround(h)) % 180) + 180) % 180; };
  vision::HsvRange r;
  r.hue_min = wrap(centre + dmin - 5);
  r.hue_max = wrap(centre + dmax + 5);
  r.saturation_min = std::max(40, static_cast<int>(0.7 * smin));
  r.value_min = std::max(20, static_cast<int>(0.6 * vmin));
  return r;
}

Material draw_neighbour_material(const AppearanceConfig& config, Rng& rng) {
  config.validate();
  return distractor_material(config, config.target_hue_deg, rng);
}

}  // namespace seegrasp::sim
