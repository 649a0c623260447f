#pragma once
// What the camera "detects" in a demonstration, with the kinds of error a real detector makes, so
// that a policy trained in simulation has seen imperfect iconic images before it meets a real one
// (paper §4.1: detector -> segmentation -> iconic circle). Labels never see the noise: they come
// from the ground-truth pose; only the recorded image is perturbed.
//
//   ball (camera frame) --render--> mask --iconic (vision::render_iconic_from_mask)--> image
//     jitter     the mask is rendered for a ball shifted across the view and resized slightly
//                (segmentation that is off by a pixel or a few percent in size);
//     occlusion  a band of the silhouette next to the top or bottom image edge is cleared (the
//                fingers move along the camera's y axis, so they cut into the view from there);
//     box        a detector's bounding box instead of a mask (vision::render_iconic_from_box),
//                its edges jittered; an occluded ball's box covers only the visible part.
// Each applies to a frame independently with its probability. Sizes are fractions of the image
// side, so the same config means the same noise at every resolution.
//
// The iconic image is always made by seegrasp::vision: this file never draws a disc.
// Threading: pure functions of their arguments (the Rng is the caller's).
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::expert {

struct DetectionNoiseConfig {
  double jitter_probability = 0.5;   // per frame, in [0, 1]
  double jitter_centre = 0.003;      // standard deviation of the shift, fraction of the image side
  double jitter_radius = 0.02;       // standard deviation of the relative size change
  double occlusion_probability = 0.1;    // per frame, in [0, 1]
  double occlusion_max_fraction = 0.3;   // at most this fraction of the silhouette's height, [0, 1)
  double box_probability = 0.2;      // per frame, in [0, 1]
  double box_jitter = 0.004;         // standard deviation of each box edge, fraction of the side

  // Every probability 0: the exact silhouette (for tests of geometry).
  static DetectionNoiseConfig none();
  bool any() const;
  // Throws ConfigError naming the field.
  void validate() const;
};

// What was applied to one frame.
struct AppliedNoise {
  bool jitter = false;
  bool occlusion = false;
  bool box = false;
};

// Renders what the camera detects of a ball of `radius` (m) at `camera_p_ball` (m, camera frame)
// into `mask` (the camera's resolution, CV_8UC1; scratch, allocation-free once sized) and the
// iconic image into `out` (see vision::render_iconic_from_mask: `out` is reused when it already has
// the right size and type, e.g. a header over the caller's buffer). Draws from `rng` only for noise
// that is enabled. Without noise the result equals render_iconic_from_mask of the exact mask.
// Throws ConfigError for an invalid config, a non-finite position or radius <= 0.
vision::Detection render_detection(const sim::PinholeCamera& camera,
                                   const Eigen::Vector3d& camera_p_ball, double radius,
                                   const DetectionNoiseConfig& noise, Rng& rng,
                                   const vision::IconicConfig& image, cv::Mat& mask, cv::Mat& out,
                                   AppliedNoise* applied = nullptr);

}  // namespace seegrasp::expert
