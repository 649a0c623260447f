#pragma once
// What the colour camera's world looks like in one episode, drawn from a seed: the target's
// colour and finish, the table's surface, 0-N distractor objects of other colours and shapes on
// the table around the target, the light and the sensor. The bodies' places follow the
// simulation: the target is ColorScene::bodies[0], moved by the caller every frame; the
// distractors stay where they were drawn (they are scenery for the camera, not simulated bodies:
// nothing collides with them). Bodies that are simulated, the clutter scenario's neighbours
// (sim::Neighbour), take their look from draw_neighbour_material and their place from physics.
//
// Colours are chosen in sRGB HSV terms (what an HSV detector sees; hue in degrees, saturation and
// value in [0, 1]) and stored as linear albedo for the renderer. target_hsv_range gives the HSV
// detector's range for the target of a configuration: the hue, saturation and value its pixels
// can take over the configured hue spread and the brightness range of the lighting (fully lit to
// ambient-only shade), with margins for sensor noise.
//
// Threading: plain values and pure functions (randomness from the caller's Rng).
#include <Eigen/Core>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/color_camera.hpp"
#include "seegrasp/sim/scene.hpp"
#include "seegrasp/vision/color_segmentation.hpp"

namespace seegrasp::sim {

struct AppearanceConfig {
  // The target: red-orange like an apple or a tomato.
  double target_hue_deg = 8.0;         // sRGB hue, deg in [0, 360)
  double target_hue_jitter_deg = 6.0;  // uniform +- per episode, in [0, 30]
  double target_saturation_min = 0.75, target_saturation_max = 0.95;  // sRGB, in (0, 1]
  double target_value_min = 0.6, target_value_max = 0.9;  // sRGB value of the albedo, in (0, 1]
  double target_specular_max = 0.35;  // highlight weight drawn in [0, max], in [0, 1]
  double target_mottle_max = 0.12;    // albedo mottling drawn in [0, max], in [0, 1)

  // Distractors: how many (uniform in [min, max]), at least this far in hue from the target (a
  // quarter of them achromatic: white, grey, black), resting on the table at this distance from
  // the target's centre (m, along the table).
  int distractors_min = 0, distractors_max = 0;                     // in [0, 8]
  double distractor_hue_gap_deg = 60.0;                             // in [0, 150]
  double distractor_distance_min = 0.08;                            // m, > 0
  double distractor_distance_max = 0.20;                            // m, >= min
  double distractor_size_min = 0.015, distractor_size_max = 0.045;  // m, half extents

  // Lighting variation: off, the default light (elevation 60 deg, intensity 0.9, ambient 0.3);
  // on, elevation 30-85 deg at any azimuth, intensity 0.5-1.3, ambient 0.12-0.4 and exposure
  // -0.7..+0.7 EV, per episode.
  bool vary_lighting = false;
  // The table's surface from a palette of wood, laminate, stone and cloth (all at saturation
  // <= 0.35); off: light wood.
  bool vary_table = true;
  // Sensor: noise, blur. With vary_sensor the noise is scaled by 0.5-2x and the blur drawn in
  // [0.2, 1.0] px, plus a motion blur of up to 1.5 px.
  SensorConfig sensor{.shot_noise = 0.0015, .read_noise = 0.004, .blur_px = 0.4};
  bool vary_sensor = false;

  // Throws ConfigError naming the field.
  void validate() const;
};

// The scene of one episode: bodies[0] is the target (a sphere of `target_radius` at
// `target_position`, base frame), then the distractors. `table` is the episode's table.
// Throws ConfigError for an invalid config or radius.
ColorScene draw_appearance(const AppearanceConfig& config, const TableConfig& table,
                           const Eigen::Vector3d& target_position, double target_radius, Rng& rng);

// The look of a body the simulation places itself (a clutter neighbour, sim::Neighbour): a
// distractor's colour (at least distractor_hue_gap_deg from the configured target hue, or
// achromatic), gloss and mottling. Throws ConfigError for an invalid config.
Material draw_neighbour_material(const AppearanceConfig& config, Rng& rng);

// The HSV detector's range for this configuration's target (see the file comment).
vision::HsvRange target_hsv_range(const AppearanceConfig& config);

// sRGB HSV (hue deg, saturation and value in [0, 1]) -> linear RGB albedo.
cv::Vec3d albedo_from_hsv(double hue_deg, double saturation, double value);

}  // namespace seegrasp::sim
