#include "seegrasp/sim/scene.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

void check_vector(const char* where, const char* field, const Eigen::Vector3d& v) {
  if (!v.allFinite()) {
    std::ostringstream value;
    value << "(" << v.transpose() << ")";
    check::fail(where, field, value.str(), "three finite numbers");
  }
}

}  // namespace

void TableConfig::validate() const {
  check_vector("TableConfig", "pivot", pivot);
  if (!(std::isfinite(tilt_deg) && tilt_deg >= 0 && tilt_deg < 80)) {
    check::fail("TableConfig", "tilt_deg", tilt_deg, "degrees in [0, 80)");
  }
  check::finite("TableConfig", "tilt_azimuth_deg", tilt_azimuth_deg);
}

Eigen::Vector3d TableConfig::normal() const {
  const double t = tilt_deg * kDegToRad, a = tilt_azimuth_deg * kDegToRad;
  return Eigen::Vector3d(std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t));
}

TableAxes table_axes(const TableConfig& table) {
  TableAxes a;
  a.n = table.normal();
  a.u = a.n.cross(Eigen::Vector3d::UnitY());
  if (a.u.norm() < 1e-6) a.u = a.n.cross(Eigen::Vector3d::UnitX());
  a.u.normalize();
  a.v = a.n.cross(a.u);
  return a;
}

double TableConfig::signed_distance(const Eigen::Vector3d& point) const {
  return normal().dot(point - pivot);
}

Eigen::Vector3d TableConfig::ball_resting_at(double x, double y, double radius) const {
  const Eigen::Vector3d n = normal();
  // Surface point above (x, y): n . (p - pivot) = 0 solved for z (n.z = cos(tilt) > 0).
  const double z = pivot.z() - (n.x() * (x - pivot.x()) + n.y() * (y - pivot.y())) / n.z();
  return Eigen::Vector3d(x, y, z) + radius * n;
}

ObjectPath ObjectPath::fixed(const Eigen::Vector3d& position) {
  check_vector("ObjectPath::fixed", "position", position);
  ObjectPath t(Kind::Fixed);
  t.origin_ = position;
  return t;
}

ObjectPath ObjectPath::line(const Eigen::Vector3d& start, const Eigen::Vector3d& velocity) {
  check_vector("ObjectPath::line", "start", start);
  check_vector("ObjectPath::line", "velocity", velocity);
  ObjectPath t(Kind::Line);
  t.origin_ = start;
  t.velocity_ = velocity;
  return t;
}

ObjectPath ObjectPath::circle(const Eigen::Vector3d& centre, double radius, double speed,
                                      const Eigen::Vector3d& normal, double phase) {
  check_vector("ObjectPath::circle", "centre", centre);
  check_vector("ObjectPath::circle", "normal", normal);
  check::positive("ObjectPath::circle", "radius", radius);
  check::finite("ObjectPath::circle", "speed", speed);
  check::finite("ObjectPath::circle", "phase", phase);
  if (normal.norm() < 1e-12)
    check::fail("ObjectPath::circle", "normal", 0, "a non-zero vector");
  ObjectPath t(Kind::Circle);
  const Eigen::Vector3d n = normal.normalized();
  Eigen::Vector3d u = Eigen::Vector3d::UnitX() - n.x() * n;
  if (u.norm() < 1e-6) u = Eigen::Vector3d::UnitY() - n.y() * n;
  t.axis_u_ = u.normalized();
  t.axis_v_ = n.cross(t.axis_u_);
  t.origin_ = centre;
  t.radius_ = radius;
  t.angular_speed_ = speed / radius;
  t.phase_ = phase;
  return t;
}

ObjectPath ObjectPath::custom(std::function<Eigen::Vector3d(double)> position) {
  if (!position) throw ConfigError("ObjectPath::custom: the callable is empty");
  ObjectPath t(Kind::Custom);
  t.custom_ = std::move(position);
  return t;
}

Eigen::Vector3d ObjectPath::position(double t) const {
  switch (kind_) {
    case Kind::Fixed:
      return origin_;
    case Kind::Line:
      return origin_ + velocity_ * t;
    case Kind::Circle: {
      const double a = phase_ + angular_speed_ * t;
      return origin_ + radius_ * (std::cos(a) * axis_u_ + std::sin(a) * axis_v_);
    }
    case Kind::Custom: {
      const Eigen::Vector3d p = custom_(t);
      if (!p.allFinite()) {
        std::ostringstream out;
        out << "ObjectPath: the custom trajectory returned (" << p.transpose()
            << ") at t = " << t << " s";
        throw FormatError(out.str());
      }
      return p;
    }
  }
  return origin_;
}

void SceneConfig::validate() const {
  table.validate();
  object.validate();
  if (!base_R_object.allFinite() ||
      !(base_R_object.transpose() * base_R_object).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      base_R_object.determinant() < 0) {
    check::fail("SceneConfig", "base_R_object", "(not a rotation)", "a rotation matrix");
  }
  material.validate();
  support.validate();
  for (const Neighbour& n : neighbours) {
    n.shape.validate();
    n.material.validate();
    const Eigen::Isometry3d& t = n.base_T_neighbour;
    if (!t.matrix().allFinite() ||
        !(t.linear().transpose() * t.linear()).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
        t.linear().determinant() < 0) {
      check::fail("SceneConfig", "neighbours[].base_T_neighbour", "(not a rigid transform)",
                  "a finite rotation and translation");
    }
  }
  if (!start_q.allFinite()) check::fail("SceneConfig", "start_q", "non-finite", "finite angles");
}

}  // namespace seegrasp::sim
