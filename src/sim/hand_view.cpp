#include "seegrasp/sim/hand_view.hpp"

#include <algorithm>
#include <string>

#include "ray_bodies.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

VisibleBody visible_body(const ObjectShape& shape, const Eigen::Isometry3d& base_T_object) {
  VisibleBody b;
  switch (shape.kind) {
    case ObjectShape::Kind::Sphere:
      b.shape = VisibleBody::Shape::Sphere;
      break;
    case ObjectShape::Kind::Apple:
      b.shape = VisibleBody::Shape::Ellipsoid;
      break;
    case ObjectShape::Kind::Cylinder:
    case ObjectShape::Kind::LyingCylinder:
      b.shape = VisibleBody::Shape::Cylinder;
      break;
    case ObjectShape::Kind::Box:
      b.shape = VisibleBody::Shape::Box;
      break;
  }
  // Both use the object frame's semi-axes (object_shape.hpp): (R, R, R), (a, b, c), (r, r, h/2),
  // the half sides.
  b.half_extents = shape.half_extents;
  b.base_T_body = base_T_object;
  return b;
}

Material finger_material() { return {.albedo = {0.035, 0.035, 0.04}, .specular = 0.15}; }
Material pad_material() { return {.albedo = {0.09, 0.09, 0.09}, .specular = 0.05}; }

std::vector<VisibleBody> link_bodies(const RobotDescription& robot, const KinematicState& state,
                                     const std::vector<int>& links) {
  std::vector<VisibleBody> out;
  for (const int link : links) {
    if (link < 0 || link >= static_cast<int>(robot.links().size()) ||
        link >= static_cast<int>(state.base_T_link.size())) {
      throw ConfigError("sim::link_bodies: link index " + std::to_string(link) +
                        ": expected an index into the robot's " +
                        std::to_string(robot.links().size()) + " links");
    }
    const std::vector<CollisionShape>& shapes = robot.links()[link].collisions;
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      if (shapes[i].type != CollisionShape::Type::Box) continue;
      VisibleBody b;
      b.shape = VisibleBody::Shape::Box;
      b.half_extents = 0.5 * shapes[i].size;
      b.base_T_body = state.base_T_link[link] * shapes[i].origin;
      b.material = i + 1 == shapes.size() ? pad_material() : finger_material();
      out.push_back(b);
    }
  }
  return out;
}

int occlude_mask(const PinholeCamera& camera, const Eigen::Isometry3d& base_T_camera,
                 const VisibleBody& object, const std::vector<VisibleBody>& occluders,
                 cv::Mat& mask) {
  const int n = camera.resolution();
  if (mask.type() != CV_8UC1 || mask.rows != n || mask.cols != n) {
    throw ConfigError("sim::occlude_mask: mask " + std::to_string(mask.cols) + "x" +
                      std::to_string(mask.rows) + ": expected the camera's " + std::to_string(n) +
                      "x" + std::to_string(n) + " CV_8UC1 silhouette");
  }
  if (!base_T_camera.matrix().allFinite()) {
    throw ConfigError("sim::occlude_mask: base_T_camera is not finite");
  }
  if (occluders.empty()) return 0;
  const Eigen::Isometry3d camera_T_base = base_T_camera.inverse();
  const detail::Body target = detail::place_body(camera, camera_T_base, object, 0);
  std::vector<detail::Body> in_front;
  for (const VisibleBody& v : occluders) {
    detail::Body b = detail::place_body(camera, camera_T_base, v, 0);
    if (b.col1 >= b.col0 && b.row1 >= b.row0) in_front.push_back(b);
  }
  const double f = camera.focal_px();
  const cv::Point2d pp = camera.principal_point();
  // One pass over the union of the occluders' screen boxes, so that a pixel two boxes may cover
  // is scaled once.
  int col0 = n, col1 = -1, row0 = n, row1 = -1;
  for (const detail::Body& b : in_front) {
    col0 = std::min(col0, b.col0), col1 = std::max(col1, b.col1);
    row0 = std::min(row0, b.row0), row1 = std::max(row1, b.row1);
  }
  const double nearest = std::max(0.0, target.camera_p_body.norm() - target.bound);
  int changed = 0;
  for (int row = row0; row <= row1; ++row) {
    std::uint8_t* px = mask.ptr<std::uint8_t>(row);
    for (int col = col0; col <= col1; ++col) {
      if (px[col] == 0) continue;
      // Of the samples that reach the object, those nothing hides; an anti-aliased edge pixel
      // whose samples all miss the object keeps the share of them that no occluder meets nearer
      // than the object's nearest point.
      int reach = 0, reach_seen = 0, clear = 0;
      for (int s = 0; s < 4; ++s) {
        // The renderer's 2 x 2 edge samples: pixel centres at integer coordinates.
        const double u = col - 0.25 + 0.5 * (s & 1), v = row - 0.25 + 0.5 * (s >> 1);
        const detail::Vec3 d((u - pp.x) / f, (v - pp.y) / f, 1.0);
        detail::Hit hit;
        const bool on_object = detail::intersect(target, detail::Vec3::Zero(), d, 1e300, &hit);
        const double t_object = on_object ? hit.t : nearest / d.norm();
        bool hidden = false;
        for (const detail::Body& o : in_front) {
          if (col < o.col0 || col > o.col1 || row < o.row0 || row > o.row1) continue;
          if (detail::intersect(o, detail::Vec3::Zero(), d, t_object, nullptr)) {
            hidden = true;
            break;
          }
        }
        reach += on_object ? 1 : 0;
        reach_seen += on_object && !hidden ? 1 : 0;
        clear += hidden ? 0 : 1;
      }
      const int seen = reach > 0 ? reach_seen : clear, of = reach > 0 ? reach : 4;
      if (seen == of) continue;
      px[col] = static_cast<std::uint8_t>((px[col] * seen + of / 2) / of);
      ++changed;
    }
  }
  return changed;
}

}  // namespace seegrasp::sim
