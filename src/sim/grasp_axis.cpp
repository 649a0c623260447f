#include "seegrasp/sim/grasp_axis.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace seegrasp::sim {

namespace {

// Sides within this fraction of each other make a square box (a quarter-turn symmetry).
constexpr double kSquareTolerance = 0.05;
// A grasp axis closer than this to the optical axis has no usable direction in the image.
constexpr double kEndOn = 0.1;  // rad

bool square(const ObjectShape& shape) {
  if (shape.kind != ObjectShape::Kind::Box) return false;
  const double a = shape.half_extents.x(), b = shape.half_extents.y();
  return std::abs(a - b) <= kSquareTolerance * std::max(a, b);
}

// The object-frame direction the fingers should close along, or none for a round object.
std::optional<Eigen::Vector3d> grasp_axis(const ObjectShape& shape) {
  // A lying cylinder is squeezed across its axis: along its x, level as it rests.
  if (shape.kind == ObjectShape::Kind::LyingCylinder) return Eigen::Vector3d::UnitX();
  if (shape.kind != ObjectShape::Kind::Box) return std::nullopt;
  return shape.half_extents.x() <= shape.half_extents.y() ? Eigen::Vector3d::UnitX()
                                                          : Eigen::Vector3d::UnitY();
}

double wrap(double angle, double period) {
  // Into (-period/2, period/2].
  angle = std::fmod(angle, period);
  if (angle <= -0.5 * period) angle += period;
  if (angle > 0.5 * period) angle -= period;
  return angle;
}

// A direction's image angle from the fingers' closing direction (the image's y, pi/2), wrapped
// to `period`; none for a direction within kEndOn of the optical axis.
std::optional<double> image_angle(const Eigen::Vector3d& camera_axis, double period) {
  if (std::hypot(camera_axis.x(), camera_axis.y()) < std::sin(kEndOn) * camera_axis.norm()) {
    return std::nullopt;
  }
  return wrap(std::atan2(camera_axis.y(), camera_axis.x()) - 0.5 * std::numbers::pi, period);
}

}  // namespace

bool has_grasp_axis(const ObjectShape& shape) { return grasp_axis(shape).has_value(); }

std::optional<double> grasp_axis_angle(const ObjectShape& shape,
                                       const Eigen::Matrix3d& camera_R_object) {
  const std::optional<Eigen::Vector3d> axis = grasp_axis(shape);
  if (!axis) return std::nullopt;
  return image_angle(camera_R_object * *axis,
                     square(shape) ? 0.5 * std::numbers::pi : std::numbers::pi);
}

std::optional<double> closing_line_angle(const Eigen::Vector3d& camera_axis) {
  return image_angle(camera_axis, std::numbers::pi);
}

std::optional<Eigen::Vector3d> clearest_closing_line(
    const Eigen::Vector3d& base_p_object, const std::vector<Eigen::Vector3d>& base_p_neighbours) {
  std::vector<double> directions;
  for (const Eigen::Vector3d& p : base_p_neighbours) {
    const Eigen::Vector2d d = (p - base_p_object).head<2>();
    if (d.norm() > 1e-9) directions.push_back(std::atan2(d.y(), d.x()));
  }
  if (directions.empty()) return std::nullopt;
  double best = 0.0, best_clearance = -1.0;
  for (int step = 0; step < 180; ++step) {
    const double t = step * std::numbers::pi / 180.0;
    double clearance = std::numbers::pi;
    for (double a : directions) clearance = std::min(clearance, std::abs(wrap(a - t, std::numbers::pi)));
    if (clearance > best_clearance) best = t, best_clearance = clearance;
  }
  return Eigen::Vector3d(std::cos(best), std::sin(best), 0.0);
}

double grasp_axis_width(const ObjectShape& shape, const Eigen::Matrix3d& camera_R_object) {
  if (const std::optional<Eigen::Vector3d> axis = grasp_axis(shape)) {
    return 2.0 * shape.support(*axis);
  }
  return 2.0 * shape.support(camera_R_object.transpose() * Eigen::Vector3d::UnitY());
}

Eigen::Vector3d grasp_point(const ObjectShape& shape) {
  if (shape.kind != ObjectShape::Kind::Cylinder && shape.kind != ObjectShape::Kind::Box) {
    return Eigen::Vector3d::Zero();
  }
  return Eigen::Vector3d(0.0, 0.0, std::max(0.0, shape.half_extents.z() - kGraspDepthBelowTop));
}

}  // namespace seegrasp::sim
