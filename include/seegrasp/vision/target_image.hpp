#pragma once
// The fixed target image (paper §4): the disc the ball makes in the camera when it sits at the
// grasp point. It is the same for every object; the authors' image is 480 x 480 with a disc of
// radius ~113 px centred on black, i.e. a radius of 113/480 of the image side. Because it is
// fixed, the distance at which the ball's image matches it depends on the ball's radius and the
// camera's FOV (sim::grasp_distance computes it); the virtual gripper's reach is set to that.
//
// Threading: pure functions.
#include <opencv2/core.hpp>

#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::vision {

struct TargetImageConfig {
  // Disc radius as a fraction of the image side (dimensionless), in (0, 0.5].
  double radius_fraction = 113.0 / 480.0;
  // Throws ConfigError naming the field.
  void validate() const;
};

// The target disc in the coordinates of a `size` x `size` image: centred on the image centre
// ((size - 1) / 2 in both axes) with radius radius_fraction * size px.
// Throws ConfigError for an invalid config or size < 1.
Circle target_circle(int size, const TargetImageConfig& target = {});

// Renders the target image into `out` (created as config.size^2, CV_8UC(config.channels) if it is
// not already that; no allocation afterwards). Throws ConfigError for invalid configs.
void render_target_image(const IconicConfig& config, const TargetImageConfig& target, cv::Mat& out);

// The same, allocating.
cv::Mat target_image(const IconicConfig& config = {}, const TargetImageConfig& target = {});

// Per-camera targets: the disc `reference` is at a camera of `reference_fov_deg`, seen instead
// through a camera of `fov_deg` with the object at the same distance. A pinhole image scales with
// the focal length, so the radius becomes radius_fraction * tan(reference / 2) / tan(fov / 2) and
// the grasp distance stays that of the reference camera (a camera mount that does not change with
// the lens). Throws ConfigError naming the FOV for a FOV outside (0, 180) or a disc that would
// not fit the image (radius fraction > 0.5, e.g. 20 deg from 70 deg).
TargetImageConfig target_for_camera(const TargetImageConfig& reference, double reference_fov_deg,
                                    double fov_deg);

}  // namespace seegrasp::vision
