#include "seegrasp/sim/object_shape.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "seegrasp/core/comma_list.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

ObjectShape ObjectShape::sphere(double radius) {
  return ObjectShape{Kind::Sphere, Eigen::Vector3d::Constant(radius)};
}

ObjectShape ObjectShape::apple(double a, double b, double c) {
  return ObjectShape{Kind::Apple, Eigen::Vector3d(a, b, c)};
}

ObjectShape ObjectShape::cylinder(double radius, double height) {
  return ObjectShape{Kind::Cylinder, Eigen::Vector3d(radius, radius, 0.5 * height)};
}

ObjectShape ObjectShape::box(const Eigen::Vector3d& half_sides) {
  return ObjectShape{Kind::Box, half_sides};
}

ObjectShape ObjectShape::lying_cylinder(double radius, double length) {
  return ObjectShape{Kind::LyingCylinder, Eigen::Vector3d(radius, radius, 0.5 * length)};
}

void ObjectShape::validate() const {
  const Eigen::Vector3d& h = half_extents;
  const bool sizes_ok = h.allFinite() && h.minCoeff() > 0;
  const bool sphere_ok = kind != Kind::Sphere || (h.x() == h.y() && h.x() == h.z());
  const bool cylinder_ok = !cylindrical() || h.x() == h.y();
  if (sizes_ok && sphere_ok && cylinder_ok) return;  // the hot path builds no message
  const std::string where = "ObjectShape(" + std::string(shape_name(kind)) + ")";
  check::positive(where, "half_extents.x", h.x());
  check::positive(where, "half_extents.y", h.y());
  check::positive(where, "half_extents.z", h.z());
  std::ostringstream value;
  value << "(" << h.transpose() << ")";
  if (!sphere_ok) check::fail(where, "half_extents", value.str(), "three equal radii");
  check::fail(where, "half_extents", value.str(), "x = y (the cylinder's radius)");
}

double ObjectShape::volume() const {
  const Eigen::Vector3d& h = half_extents;
  switch (kind) {
    case Kind::Sphere:
    case Kind::Apple:
      return 4.0 / 3.0 * std::numbers::pi * h.x() * h.y() * h.z();
    case Kind::Cylinder:
    case Kind::LyingCylinder:
      return std::numbers::pi * h.x() * h.x() * 2.0 * h.z();
    case Kind::Box:
      return 8.0 * h.x() * h.y() * h.z();
  }
  return 0.0;
}

Eigen::Vector3d ObjectShape::inertia_per_kg() const {
  const Eigen::Vector3d s = half_extents.cwiseProduct(half_extents);
  switch (kind) {
    case Kind::Sphere:
    case Kind::Apple:  // solid ellipsoid: (b^2 + c^2) / 5, ...
      return Eigen::Vector3d(s.y() + s.z(), s.x() + s.z(), s.x() + s.y()) / 5.0;
    case Kind::Cylinder:
    case Kind::LyingCylinder: {  // (3 r^2 + h^2) / 12 across, r^2 / 2 about the axis
      const double across = s.x() / 4.0 + s.z() / 3.0;
      return Eigen::Vector3d(across, across, s.x() / 2.0);
    }
    case Kind::Box:  // (sides_y^2 + sides_z^2) / 12 with sides = 2 half
      return Eigen::Vector3d(s.y() + s.z(), s.x() + s.z(), s.x() + s.y()) / 3.0;
  }
  return Eigen::Vector3d::Zero();
}

double ObjectShape::bounding_radius() const {
  const Eigen::Vector3d& h = half_extents;
  switch (kind) {
    case Kind::Sphere:
    case Kind::Apple:
      return h.maxCoeff();
    case Kind::Cylinder:
    case Kind::LyingCylinder:
      return std::hypot(h.x(), h.z());
    case Kind::Box:
      return h.norm();
  }
  return 0.0;
}

double ObjectShape::support(const Eigen::Vector3d& direction) const {
  const double norm = direction.norm();
  if (!(norm > 0) || !direction.allFinite()) {
    throw ConfigError("ObjectShape::support: direction must be a finite non-zero vector");
  }
  const Eigen::Vector3d d = direction / norm;
  const Eigen::Vector3d& h = half_extents;
  switch (kind) {
    case Kind::Sphere:
      return h.x();
    case Kind::Apple:
      return h.cwiseProduct(d).norm();
    case Kind::Cylinder:
    case Kind::LyingCylinder:
      return h.x() * std::hypot(d.x(), d.y()) + h.z() * std::abs(d.z());
    case Kind::Box:
      return h.dot(d.cwiseAbs());
  }
  return 0.0;
}

DensityRange typical_density(ObjectShape::Kind kind) {
  switch (kind) {
    case ObjectShape::Kind::Sphere:
      return {350.0, 1100.0};  // tennis ball (hollow) .. lacrosse ball (solid rubber)
    case ObjectShape::Kind::Apple:
      return {800.0, 950.0};  // apples float
    case ObjectShape::Kind::Cylinder:
    case ObjectShape::Kind::LyingCylinder:
      return {35.0, 920.0};  // an empty aluminium can .. a full one (its envelope's volume)
    case ObjectShape::Kind::Box:
      return {90.0, 970.0};  // a cereal box .. a full juice carton
  }
  return {};
}

std::string_view shape_name(ObjectShape::Kind kind) {
  switch (kind) {
    case ObjectShape::Kind::Sphere:
      return "sphere";
    case ObjectShape::Kind::Apple:
      return "apple";
    case ObjectShape::Kind::Cylinder:
      return "cylinder";
    case ObjectShape::Kind::Box:
      return "box";
    case ObjectShape::Kind::LyingCylinder:
      return "lying-cylinder";
  }
  return "?";
}

ObjectShape::Kind parse_shape(std::string_view name, std::string_view where) {
  for (auto kind : {ObjectShape::Kind::Sphere, ObjectShape::Kind::Apple,
                    ObjectShape::Kind::Cylinder, ObjectShape::Kind::Box,
                    ObjectShape::Kind::LyingCylinder}) {
    if (name == shape_name(kind)) return kind;
  }
  throw ConfigError(std::string(where) + " = \"" + std::string(name) +
                    "\": expected sphere, apple, cylinder, box or lying-cylinder");
}

std::vector<ObjectShape::Kind> parse_shape_list(std::string_view text, std::string_view where) {
  if (text == "mix") {
    return {ObjectShape::Kind::Sphere, ObjectShape::Kind::Apple, ObjectShape::Kind::Cylinder,
            ObjectShape::Kind::Box};
  }
  std::vector<ObjectShape::Kind> out;
  for (const std::string_view name : comma_list(text)) out.push_back(parse_shape(name, where));
  return out;
}

}  // namespace seegrasp::sim
