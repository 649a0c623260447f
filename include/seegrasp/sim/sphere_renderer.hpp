#pragma once
// What the camera sees of the ball: the exact perspective silhouette of a sphere, as an
// anti-aliased segmentation mask, and its analytic projection.
//
// The rays that hit a sphere of radius R centred at C (camera frame) form a circular cone; its
// cut with the image plane is the silhouette, an ellipse whenever the sphere is in front of the
// camera plane (C.z > R). With K = |C|^2 - R^2 the ellipse has, in pixels,
//   centre      (cx, cy) + f * (C.x, C.y) * C.z / (C.z^2 - R^2)   (NOT the centre's projection)
//   semi-axes   a = f R sqrt(K) / (C.z^2 - R^2)  along the radial direction atan2(C.y, C.x),
//               b = f R / sqrt(C.z^2 - R^2)      across it.
// On the optical axis a = b = f tan(asin(R / |C|)).
//
// Anti-aliasing: a pixel's value is 255 * clamp(0.5 + s, 0, 1), s the signed distance (px) of
// its centre to the silhouette's edge (second-order estimate along the gradient of the cone's
// quadratic Q(u, v)) -- the same ramp as vision::draw_disc, so a ball at the grasp distance and
// the target disc give the same image; pixels certainly inside are 255 without evaluation. The
// mask's coverage-weighted centroid and area therefore match the ellipse's centre and pi a b to a
// few hundredths of a pixel (tested to 0.5 px). Only the silhouette's bounding box is evaluated
// (rows and columns grown by one pixel); the rest of the mask is cleared with memset.
//
// Only the ball is drawn: no table, no arm, no fingers (the gripper is virtual).
// Threading: pure functions; allocate nothing once the mask has the camera's size.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "seegrasp/sim/camera.hpp"

namespace seegrasp::sim {

enum class SilhouetteKind {
  Ellipse,    // sphere in front of the camera plane (C.z > R): a bounded ellipse
  Unbounded,  // sphere cut by the camera plane (|C.z| <= R, camera outside): a parabola or
              // hyperbola branch; rendered per pixel over the whole image
  Behind,     // sphere entirely behind the camera plane (C.z < -R): nothing visible
  Inside,     // camera inside the sphere (|C| <= R): every pixel covered
};

struct SphereProjection {
  SilhouetteKind kind = SilhouetteKind::Behind;
  // The following are meaningful for kind == Ellipse only (zero otherwise).
  cv::Point2d centre;             // px, ellipse centre = centroid of the full silhouette
  double semi_major = 0;          // px, a (radial direction)
  double semi_minor = 0;          // px, b
  double angle = 0;               // rad, direction of the major axis from image +x toward +y
  double area_px = 0;             // px^2, pi a b
  double equal_area_radius = 0;   // px, sqrt(a b): the iconic disc's radius
  cv::Point2d centre_projection;  // px, projection of the sphere's centre
  cv::Rect2d bounds;              // px, axis-aligned box of the full ellipse (may leave the image)
  // The silhouette reaches into the image: true for Inside, for Unbounded when some pixel could
  // be covered, and for Ellipse when `bounds` overlaps the image square.
  bool in_view = false;
  // For Ellipse: the whole ellipse (grown by half a pixel) lies inside the image, so the mask's
  // centroid and area equal the analytic ones.
  bool fully_in_view = false;
};

// The analytic silhouette of a sphere of `radius` (m, > 0) centred at `camera_p_centre` (m, camera
// frame). Throws ConfigError for a non-finite centre or a radius that is not > 0.
SphereProjection project_sphere(const PinholeCamera& camera, const Eigen::Vector3d& camera_p_centre,
                                double radius);

// Renders the silhouette into `mask` (created as resolution^2 CV_8UC1 if it is not already that;
// no allocation afterwards) and returns its projection. Same throws as project_sphere.
SphereProjection render_sphere_mask(const PinholeCamera& camera,
                                    const Eigen::Vector3d& camera_p_centre, double radius,
                                    cv::Mat& mask);

}  // namespace seegrasp::sim
