#pragma once
// The objects the hand grasps: rigid convex bodies of uniform density.
//
//   Sphere    a ball of radius R (what the policy is trained on);
//   Apple     an ellipsoid, slightly flattened and slightly asymmetric: semi-axes a > b across and
//             c < b along its axis (a fruit is wider than tall and rarely round in plan view);
//   Cylinder  an upright can: radius r, height h, axis along the object's z;
//   LyingCylinder  the same body on its side: radius r, length h, axis along the object's z,
//             which lies horizontal when it rests (expert::rest_orientation);
//   Box       a cuboid.
//
// Object frame: origin at the centre, which is also the centre of mass; z is the axis that points
// up when the object rests upright (a lying cylinder's rests horizontal). half_extents are the semi-axes along the object's x, y, z:
// (R, R, R), (a, b, c), (r, r, h / 2) or the box's half sides.
//
// Units: m, kg. Threading: plain values and pure functions.
#include <Eigen/Core>
#include <string_view>
#include <vector>

namespace seegrasp::sim {

struct ObjectShape {
  enum class Kind { Sphere, Apple, Cylinder, Box, LyingCylinder };
  Kind kind = Kind::Sphere;
  Eigen::Vector3d half_extents{0.03, 0.03, 0.03};  // m, each > 0 (see the file comment)

  static ObjectShape sphere(double radius);
  static ObjectShape apple(double a, double b, double c);
  static ObjectShape cylinder(double radius, double height);
  static ObjectShape box(const Eigen::Vector3d& half_sides);
  static ObjectShape lying_cylinder(double radius, double length);
  // Cylinder or LyingCylinder: the same geometry in the object frame.
  bool cylindrical() const { return kind == Kind::Cylinder || kind == Kind::LyingCylinder; }

  // Throws ConfigError naming the field: non-finite or non-positive sizes, a sphere whose three
  // radii differ, a cylinder whose x and y radii differ.
  void validate() const;

  double volume() const;  // m^3
  // Principal moments of inertia about the centre, object axes, per kg of mass (m^2).
  Eigen::Vector3d inertia_per_kg() const;
  // Radius of the smallest sphere about the centre that holds the object (m).
  double bounding_radius() const;
  // The support function: the largest extent of the object along `direction` (object frame,
  // any non-zero vector; it is normalised) from its centre (m). For a symmetric convex body the
  // object's width along a direction is twice this.
  double support(const Eigen::Vector3d& direction) const;
};

// What such an object weighs per volume, kg/m^3, as the range a table's objects span
// (docs/simulation.md, "Masses", gives the sources): a ball from a hollow tennis ball to a solid
// rubber one, an apple, a drink can from empty to full, a carton from a cereal box to a full
// juice carton. Mass = density x ObjectShape::volume().
struct DensityRange {
  double min = 0.0;
  double max = 0.0;
};
DensityRange typical_density(ObjectShape::Kind kind);

// "sphere" | "apple" | "cylinder" | "box" | "lying-cylinder".
std::string_view shape_name(ObjectShape::Kind kind);
// Throws ConfigError naming `where` and the allowed names.
ObjectShape::Kind parse_shape(std::string_view name, std::string_view where);
// A comma-separated list of names ("sphere,apple"); "mix" stands for the four upright ones
// (sphere, apple, cylinder, box), as before the lying cylinder existed. Throws ConfigError
// naming `where` for an unknown or empty name.
std::vector<ObjectShape::Kind> parse_shape_list(std::string_view text, std::string_view where);

}  // namespace seegrasp::sim
