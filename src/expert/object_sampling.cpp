#include "seegrasp/expert/object_sampling.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/sim/camera.hpp"

namespace seegrasp::expert {

sim::ObjectShape draw_shape(sim::ObjectShape::Kind kind, double size, Rng& rng) {
  check::positive("draw_shape", "size", size);
  switch (kind) {
    case sim::ObjectShape::Kind::Sphere:
      return sim::ObjectShape::sphere(size);
    case sim::ObjectShape::Kind::Apple: {
      const double b = rng.uniform(0.88, 0.96), c = rng.uniform(0.78, 0.90);
      return sim::ObjectShape::apple(size, b * size, c * size);
    }
    case sim::ObjectShape::Kind::Cylinder:
      return sim::ObjectShape::cylinder(size, rng.uniform(2.0, 3.0) * size);
    case sim::ObjectShape::Kind::LyingCylinder:
      // 2.4-3 radii long: its top view at least 1.2 times longer than wide, so the iconic
      // ellipse (min_elongation 1.15) always shows its axis and the hand always turns to it.
      return sim::ObjectShape::lying_cylinder(size, rng.uniform(2.4, 3.0) * size);
    case sim::ObjectShape::Kind::Box: {
      // A narrow side and a long one, as a carton has: thickness 0.9-1.1 s, length 1.24-1.4 s
      // (sides in ratios 1.13-1.56), so the long side still fits the open hand at any yaw.
      const double x = rng.uniform(0.45, 0.55), y = rng.uniform(0.62, 0.70);
      const double z = rng.uniform(0.8, 1.3);
      return sim::ObjectShape::box(size * Eigen::Vector3d(x, y, z));
    }
  }
  return sim::ObjectShape::sphere(size);
}

Eigen::Matrix3d upright_on(const sim::TableConfig& table, double yaw) {
  const Eigen::Matrix3d tilt =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), table.normal())
          .toRotationMatrix();
  return tilt * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

Eigen::Matrix3d rest_orientation(sim::ObjectShape::Kind kind, const sim::TableConfig& table,
                                 double yaw) {
  const Eigen::Matrix3d upright = upright_on(table, yaw);
  if (kind != sim::ObjectShape::Kind::LyingCylinder) return upright;
  // On its side: the axis (object z) turned a quarter about the object's x, which stays level.
  return upright * Eigen::AngleAxisd(0.5 * std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

double equivalent_radius(double grasp_distance, double fov_deg,
                         const vision::TargetImageConfig& target) {
  check::positive("equivalent_radius", "grasp_distance", grasp_distance);
  // grasp_distance is linear in the radius: D = R sqrt(1 + t^2) / t.
  return grasp_distance / sim::grasp_distance(1.0, fov_deg, target);
}

}  // namespace seegrasp::expert
