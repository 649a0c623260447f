#pragma once
// What the camera sees of an object: the exact perspective silhouette of its shape
// (object_shape.hpp) as an anti-aliased segmentation mask, and its analytic size and place.
//
//   sphere    the cone of tangent rays cut by the image plane: an ellipse (sphere_renderer.hpp);
//   apple     an ellipsoid: its tangent cone is a quadric cone too, so the silhouette is the conic
//             p^T [(m c)(m c)^T - (c^T m c - 1) m] p >= 0 (m the ellipsoid's matrix, c its centre,
//             camera frame): an ellipse when the body is in front of the camera plane;
//   cylinder  the convex hull of its two projected caps. Each cap circle is sampled finely enough
//             that the inscribed polygon's edges lie within 0.005 px of the true ellipse arcs (the
//             equal-area radius is off by less than that), then the hull is drawn as a polygon;
//   box       the convex hull of its eight projected corners, exact.
// Every silhouette is drawn with the same anti-aliasing ramp as the sphere's (255 * clamp(0.5 +
// s, 0, 1), s the signed distance of the pixel centre to the edge), so the same object gives the
// same mask through either path. A body reaching behind the camera plane is clipped at 1 mm in
// front of the camera before projection (hull shapes) or drawn per pixel (conics); a camera inside
// the body sees every pixel covered.
//
// Frames: camera_T_object is the object's pose in the camera frame (OpenCV's: x right, y down, z
// along the optical axis), m. Threading: pure functions; per-thread scratch, so no allocation after
// the first call of a thread at a given image size.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/object_shape.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::sim {

struct ObjectSilhouette {
  bool camera_inside = false;  // every pixel covered
  bool bounded = false;        // the whole body lies in front of the camera: the fields below hold
  cv::Rect2d bounds;           // px, axis-aligned box of the silhouette (may leave the image)
  double area_px = 0.0;        // px^2, analytic (the polygon's for hull shapes)
  cv::Point2d centroid;        // px, analytic centroid of the silhouette's area
  double equal_area_radius = 0.0;  // px, sqrt(area / pi): the iconic disc's radius
  bool in_view = false;            // some pixel can be covered
  bool fully_in_view = false;      // bounded and the box (grown by half a pixel) inside the image
};

// The analytic silhouette. Throws ConfigError for an invalid shape or a non-finite pose.
ObjectSilhouette project_object(const PinholeCamera& camera, const ObjectShape& shape,
                                const Eigen::Isometry3d& camera_T_object);

// Renders the silhouette into `mask` (created as resolution^2 CV_8UC1 if it is not already that)
// and returns it. Same throws as project_object.
ObjectSilhouette render_object_mask(const PinholeCamera& camera, const ObjectShape& shape,
                                    const Eigen::Isometry3d& camera_T_object, cv::Mat& mask);

// The distance (m) from the camera to the object's centre at which the object, centred on the
// optical axis with orientation camera_R_object, makes the target disc: its silhouette's
// equal-area radius equals the target's, for a camera of `fov_deg`. For a sphere this is
// grasp_distance(radius, fov_deg, target) (camera.hpp). It is where the image-based controller
// stops, so it is where the hand's reach must put the object between the pads. Throws
// ConfigError for a bad shape, rotation or FOV.
double object_grasp_distance(const ObjectShape& shape, const Eigen::Matrix3d& camera_R_object,
                             double fov_deg, const vision::TargetImageConfig& target = {});

// Its inverse: the target disc the object makes with its centre `distance` m ahead of the camera
// on the optical axis (orientation camera_R_object, a camera of `fov_deg`): the disc a camera on a
// fixed bracket `distance` behind the pads asks for, so that this object stops between them.
// Throws ConfigError for a bad shape, rotation, FOV or distance (> the object's bounding radius),
// or a disc too large for the image (radius fraction > 0.5).
vision::TargetImageConfig target_at_distance(const ObjectShape& shape,
                                             const Eigen::Matrix3d& camera_R_object, double fov_deg,
                                             double distance);

}  // namespace seegrasp::sim
