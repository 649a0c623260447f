#pragma once
// The scene around the robot: a table plane (tilt configurable), one object (object_shape.hpp) and
// its path in time, and the robot's start configuration.
//
// With the virtual gripper (WorldConfig::gripper) the object is kinematic: its centre follows the
// path, nothing collides with it. With the physical gripper it is a dynamic rigid body of the
// given material: it starts at path(t0) with the orientation base_R_object, resting on its support
// (table, pedestal, or a plate that the path moves), and from then on only contacts move it.
//
// Frame: the robot's base frame (z up, m). Time: s since World::reset.
// Threading: values; ObjectPath::position is const and reentrant (a custom callable must be
// too if shared between threads).
#include <Eigen/Geometry>
#include <functional>
#include <vector>

#include "seegrasp/sim/kinematics.hpp"
#include "seegrasp/sim/object_shape.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/physics_config.hpp"

namespace seegrasp::sim {

// A plane through `pivot` whose upward normal leans by `tilt_deg` from base +z toward the
// horizontal direction `tilt_azimuth_deg` (0 = base +x, 90 = base +y). It carries the ball in
// the static scenario and sets the object plane in the tilt experiments (paper §5.6).
struct TableConfig {
  Eigen::Vector3d pivot{0.5, 0.0, 0.0};  // m, base frame: a point of the table surface
  double tilt_deg = 0.0;                 // deg, in [0, 80); the paper works at 30, fails past 45
  double tilt_azimuth_deg = 0.0;         // deg, any finite value
  // Throws ConfigError naming the field.
  void validate() const;

  Eigen::Vector3d normal() const;  // unit, base frame, pointing up out of the surface
  // Signed distance (m) of a point above the surface (positive on the normal's side).
  double signed_distance(const Eigen::Vector3d& point) const;
  // The centre of a ball of `radius` (m) resting on the surface, above base (x, y) measured
  // vertically: the centre lies `radius` along the normal from the surface point.
  Eigen::Vector3d ball_resting_at(double x, double y, double radius) const;
};

// The table's unit normal n and tangents u, v (u x v = n), for placing things on it: u is
// n x base y (n x base x when the normal lies along y).
struct TableAxes {
  Eigen::Vector3d n, u, v;
};
TableAxes table_axes(const TableConfig& table);

// Where the object's centre is at time t (virtual gripper), or where its plate carries it
// (physical gripper).
class ObjectPath {
 public:
  enum class Kind { Fixed, Line, Circle, Custom };

  // Throws ConfigError for non-finite values.
  static ObjectPath fixed(const Eigen::Vector3d& position);
  // position(t) = start + velocity * t (m, m/s).
  static ObjectPath line(const Eigen::Vector3d& start, const Eigen::Vector3d& velocity);
  // A circle of `radius` (m, > 0) around `centre` in the plane normal to `normal`, travelled at
  // `speed` (m/s along the circle; sign = direction, right-handed about the normal), starting at
  // `phase` (rad) from a fixed in-plane direction (base x projected onto the plane, or base y if
  // the normal is along x).
  static ObjectPath circle(const Eigen::Vector3d& centre, double radius, double speed,
                               const Eigen::Vector3d& normal = Eigen::Vector3d::UnitZ(),
                               double phase = 0.0);
  // Any callable t -> position (m, base frame); it must be deterministic.
  static ObjectPath custom(std::function<Eigen::Vector3d(double)> position);

  ObjectPath() : ObjectPath(fixed(Eigen::Vector3d(0.35, 0.05, 0.04))) {}

  // Base frame, m. Throws FormatError if a custom callable returns a non-finite position.
  Eigen::Vector3d position(double t) const;
  Kind kind() const { return kind_; }

 private:
  explicit ObjectPath(Kind kind) : kind_(kind) {}
  Kind kind_ = Kind::Fixed;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();    // fixed/start/centre
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();  // line
  Eigen::Vector3d axis_u_ = Eigen::Vector3d::UnitX();   // circle in-plane basis
  Eigen::Vector3d axis_v_ = Eigen::Vector3d::UnitY();
  double radius_ = 0.0, angular_speed_ = 0.0, phase_ = 0.0;
  std::function<Eigen::Vector3d(double)> custom_;
};

// A body on the table beside the object (clutter). Physical gripper: a dynamic rigid body resting
// on the table, under gravity, that the hand, the fingers and the object can push (and it them);
// virtual gripper: it stays where it was put (nothing collides in that mode). Either way the colour
// camera draws it (eval's perception), the exact silhouette camera does not: that one sees the
// target only.
struct Neighbour {
  ObjectShape shape = ObjectShape::box(Eigen::Vector3d(0.02, 0.02, 0.02));
  // Its pose at reset (base frame): the caller puts it at rest on the table.
  Eigen::Isometry3d base_T_neighbour = Eigen::Isometry3d::Identity();
  ObjectMaterial material{};
};

struct SceneConfig {
  TableConfig table{};
  ObjectShape object = ObjectShape::sphere(0.04);
  Eigen::Matrix3d base_R_object = Eigen::Matrix3d::Identity();  // the object's orientation
  ObjectPath path{};  // default: fixed at (0.35, 0.05, 0.04), a 4 cm ball on the default table
  // Physical gripper only: the object's material and what it rests on.
  ObjectMaterial material{};
  SupportConfig support{};
  // Bodies on the table around the object (physical: rigid bodies; see Neighbour).
  std::vector<Neighbour> neighbours{};
  // The robot's configuration at World construction and reset() without arguments (rad, DOF
  // order; its size must be the robot's DOF). Default: the Panda's start pose of the libfranka
  // examples, camera looking straight down.
  Eigen::VectorXd start_q = panda::start_configuration();
  // Throws ConfigError naming the field.
  void validate() const;
};

}  // namespace seegrasp::sim
