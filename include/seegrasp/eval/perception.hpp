#pragma once
// The camera and the detector between the simulated scene and the controller's observation, for
// every controller alike (docs/perception.md):
//
//   camera   exact   the object's exact anti-aliased silhouette (the simulator's mask)
//            rgb     sim::ColorRenderer: the table, the lit object, distractors, sensor noise;
//                    the look drawn per episode (sim::AppearanceConfig)
//   detector exact | hsv[:H1,H2,S,V] | onnx:PATH (vision/detector_spec.hpp); a bare hsv uses the
//            rendered target's range (sim::target_hsv_range); exact reads the mask whatever the
//            camera (an rgb frame is still rendered, for videos and cost measurements)
//   noise    vision::DetectionNoise on the detection's circle
//   -> control::Observation::from_circle (from the exact mask without noise this equals
//      Observation::from_mask(mask, Coverage), the evaluation's path before it had a camera)
//
// Randomness: an episode's look and sensor noise come from Rng::for_item(look stream of `seed`,
// index), its detection noise from Rng::for_item(noise stream of `seed`, index): a result depends
// on (configuration, seed, index) only.
// Threading: one Perception per episode runner (per thread).
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/control/observation.hpp"
#include "seegrasp/sim/appearance.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/color_camera.hpp"
#include "seegrasp/vision/detection_noise.hpp"
#include "seegrasp/vision/detector.hpp"
#include "seegrasp/vision/detector_spec.hpp"
#include "seegrasp/vision_dnn/onnx_detector.hpp"

namespace seegrasp::eval {

enum class CameraKind { Exact, Rgb };
// "exact" | "rgb"; parse throws ConfigError naming `where` and the allowed names.
std::string_view camera_name(CameraKind kind);
CameraKind parse_camera(std::string_view name, std::string_view where);
// The detector a camera is read with when none is named: "exact" (the silhouette) for the exact
// camera, "hsv" (the rendered object's colour range) for the colour camera.
std::string_view default_detector(CameraKind kind);

struct PerceptionConfig {
  CameraKind camera = CameraKind::Exact;
  vision::DetectorSpec detector{};  // exact (default), hsv[:range], onnx:PATH
  // The ONNX detector's settings other than the model, which comes from `detector`.
  vision_dnn::OnnxDetectorConfig onnx{};
  // The colour camera's look (rgb): distractors, lighting and sensor variation.
  sim::AppearanceConfig appearance{};
  vision::DetectionNoiseConfig noise{};
  // The noise applied is vision::scaled(noise, noise_scale): a sweep's axis (>= 0, 1 = as given).
  double noise_scale = 1.0;
  // Throws ConfigError naming the field: an image detector (hsv, onnx) on the exact camera,
  // invalid appearance or noise.
  void validate() const;
  // One line for reports: "camera rgb, detector hsv:176,12,133,52, noise centre_jitter_px=2 ...".
  std::string describe() const;
};

class Perception {
 public:
  // Builds the detector (an ONNX model is loaded here). Throws ConfigError, and what
  // vision_dnn::OnnxDetector's constructor throws.
  Perception(const PerceptionConfig& config, std::uint64_t seed);
  ~Perception();
  Perception(Perception&&) noexcept;
  Perception& operator=(Perception&&) noexcept;

  // A new episode: its look from (seed, index) around `target` (bodies[0] of the scene; its pose
  // is moved by observe()) on `table`, with `scenery` (static bodies such as a pedestal, drawn
  // in grey) after it; the detector's track and the noise's latency line are cleared. Throws
  // ConfigError for an invalid target, scenery or table.
  void begin_episode(std::uint64_t index, const sim::TableConfig& table,
                     const sim::VisibleBody& target,
                     const std::vector<sim::VisibleBody>& scenery = {});

  // The episode's simulated neighbours (sim::Neighbour, clutter), after begin_episode: the colour
  // camera draws them with a look from sim::draw_neighbour_material at the poses move_neighbours
  // gives; the exact camera does not see them (its mask is the target's). Throws ConfigError for
  // an invalid body.
  void add_neighbours(const std::vector<sim::VisibleBody>& neighbours);
  // Their poses now (base frame), in add_neighbours' order; a count other than theirs throws
  // ConfigError.
  void move_neighbours(const std::vector<Eigen::Isometry3d>& base_T_neighbours);
  // The hand's fingers as they are now (sim::World::visible_hand, base frame, their own
  // materials), for the colour camera: drawn in front of everything they hide, each frame where
  // the last call put them, until the next begin_episode. The exact camera's mask carries their
  // occlusion already (sim::WorldConfig::hand_in_view). Throws ConfigError for an invalid body.
  void set_hand(const std::vector<sim::VisibleBody>& hand);
  // One camera frame: the camera at base_T_camera, the target at base_T_target (base frame),
  // `exact_mask` the target's exact silhouette at the camera's resolution (CV_8UC1 coverage).
  // "Nothing found" is Observation::none(); throws only what the detector throws for a frame it
  // cannot read at all (a programming error, not data).
  control::Observation observe(const sim::PinholeCamera& camera,
                               const Eigen::Isometry3d& base_T_camera,
                               const Eigen::Isometry3d& base_T_target, const cv::Mat& exact_mask);

  // The last frame: the colour image (rgb) or the exact mask, the detector's result (its mask
  // points into the detector's buffer) and the noise applied.
  const cv::Mat& last_image() const;
  const vision::DetectorResult& last_detection() const;
  const vision::AppliedNoise& last_noise() const;
  // The episode's colour scene (rgb; empty bodies otherwise).
  const sim::ColorScene& scene() const;
  const PerceptionConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::eval
