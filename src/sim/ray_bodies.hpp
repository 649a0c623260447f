#pragma once
// Rays against the colour camera's bodies (private to seegrasp::sim): the exact ray-surface
// intersections of color_camera.hpp's shapes, shared by the colour renderer and by the exact
// silhouette's occlusion (hand_view.hpp), so that the two cameras agree on what hides what.
//
// Frames: everything in the camera frame (x right, y down, z along the optical axis), m.
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/color_camera.hpp"

namespace seegrasp::sim::detail {

using Vec3 = Eigen::Vector3d;

struct Body {
  VisibleBody::Shape shape;
  Eigen::Matrix3d camera_R_body;
  Vec3 camera_p_body;
  Vec3 half, inv_half;
  double bound = 0;
  int col0 = 0, col1 = -1, row0 = 0, row1 = -1;  // pixels whose rays can hit it
  const Material* material = nullptr;
  std::uint64_t seed = 0;
};

struct Hit {
  double t = 0;
  Vec3 normal = Vec3::Zero();  // camera frame, unit, facing the ray
  Vec3 local = Vec3::Zero();   // body frame point (for mottling)
};

constexpr double kEps = 1e-9;


double bounding_radius_of(VisibleBody::Shape shape, const Eigen::Vector3d& half_extents);

// Nearest hit with t in (kEps, t_max) of the ray o + t d (camera frame); false if none. `hit`
// (the normal and body point) is filled only where given.
bool intersect(const Body& b, const Vec3& o, const Vec3& d, double t_max, Hit* hit);

// Whether the ray from `o` toward the unit direction `l` hits any body (a shadow).
bool occluded(const std::vector<Body>& bodies, const Vec3& o, const Vec3& l);

// The body as the renderer needs it: in the camera frame, with its screen box (the pixels, inclusive,
// whose rays can reach its bounding sphere; the whole image when that reaches the camera plane).
Body place_body(const PinholeCamera& camera, const Eigen::Isometry3d& camera_T_base,
                const VisibleBody& v, std::uint64_t seed);

}  // namespace seegrasp::sim::detail
