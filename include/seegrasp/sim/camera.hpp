#pragma once
// The eye-in-hand pinhole camera and the grasp geometry.
//
// Camera frame = OpenCV's: x to the right of the image, y down, z along the optical axis. On the
// Panda it is the URDF link "panda_camera", fixed to the hand with the hand's orientation, so
// camera frame = tool frame (image x = tool x, image y = tool y, optical axis = tool z) and a
// velocity in the tool frame is the same vector in the camera frame.
//
// Images are square, `resolution` px a side, without distortion; the principal point is the image
// centre, ((N - 1) / 2, (N - 1) / 2) in pixel-centre coordinates (vision/circle.hpp), and the FOV
// is the full angle across the side: focal length f = (N / 2) / tan(fov / 2) px. A point (X, Y, Z)
// in the camera frame (Z > 0) projects to (cx + f X / Z, cy + f Y / Z).
//
// Grasp geometry (paper §4.2.1, §5.4): the target image is a fixed disc; the ball's image equals
// it when the ball is on the optical axis at distance D from the camera with
//   f tan(asin(R / D)) = radius_fraction * N   (the silhouette of a sphere seen on-axis)
// i.e. D = R sqrt(1 + t^2) / t with t = 2 radius_fraction tan(fov / 2). The virtual (not
// simulated) gripper's reach is D: its grasp point is camera origin + D * optical axis.
//
// Threading: immutable values, pure functions.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <optional>

#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::sim {

struct CameraConfig {
  double fov_deg = 70.0;  // deg, full angle across the square image, in (0, 180); 70 = RealSense
  int resolution = 224;   // px, width = height, in [8, 4096]
  // Throws ConfigError naming the field.
  void validate() const;
};

class PinholeCamera {
 public:
  // Throws ConfigError for an invalid config.
  explicit PinholeCamera(const CameraConfig& config = {});

  const CameraConfig& config() const { return config_; }
  int resolution() const { return config_.resolution; }
  double fov_rad() const;
  double focal_px() const { return focal_px_; }  // px
  cv::Point2d principal_point() const;           // px
  cv::Size image_size() const { return {config_.resolution, config_.resolution}; }

  // Pixel of a point given in the camera frame (m); nullopt if it is not in front (z <= 0) or
  // not finite. The pixel may lie outside the image.
  std::optional<cv::Point2d> project(const Eigen::Vector3d& camera_p_point) const;
  // Unit direction (camera frame) of the ray through a pixel.
  Eigen::Vector3d ray(cv::Point2d pixel) const;

 private:
  CameraConfig config_;
  double focal_px_;
};

// The camera-to-ball distance (m) at which a ball of `ball_radius` (m, > 0) seen on the optical
// axis makes the target disc, for a camera of `fov_deg` (in (0, 180)). Independent of the
// resolution. Throws ConfigError naming the bad argument.
double grasp_distance(double ball_radius, double fov_deg,
                      const vision::TargetImageConfig& target = {});

// Radius (px) of the silhouette of a ball of `ball_radius` (m) on the optical axis at `distance`
// (m, > ball_radius): f tan(asin(R / D)). Throws ConfigError for bad arguments.
double on_axis_silhouette_radius(const PinholeCamera& camera, double ball_radius, double distance);

// A camera rotation base_R_camera (columns = camera x, y, z in the base frame) whose optical axis
// is `optical_axis` and whose image "down" (y) is as close as possible to `image_down_hint`.
// Up-down grasp of the Panda at its start pose: axis (0, 0, -1), hint (0, -1, 0) gives
// diag(1, -1, -1). Side grasp along +x with the image upright: axis (1, 0, 0), hint (0, 0, -1).
// Throws ConfigError if either vector is zero or non-finite or they are parallel.
Eigen::Matrix3d camera_rotation_looking_along(const Eigen::Vector3d& optical_axis,
                                              const Eigen::Vector3d& image_down_hint);

// The same with a position (base_p_camera): the pose base_T_camera.
Eigen::Isometry3d camera_pose_looking_along(const Eigen::Vector3d& position,
                                            const Eigen::Vector3d& optical_axis,
                                            const Eigen::Vector3d& image_down_hint);

}  // namespace seegrasp::sim
