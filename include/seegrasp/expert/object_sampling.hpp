#pragma once
// The objects of the demonstrations and evaluations: each shape's proportions, drawn around one
// size s (m), and the equivalent radius the expert's field is scaled by.
//
//   sphere    radius s;
//   apple     semi-axes s across, 0.88-0.96 s across the other way, 0.78-0.90 s tall: a fruit,
//             slightly flattened and not round in plan view (an ellipsoid);
//   cylinder  radius s, height 2-3 s (a can), standing;
//   lying cylinder  radius s, length 2.4-3 s, on its side (its top view 1.2-1.5 times longer
//             than wide, always an ellipse to the iconic image);
//   box       half sides 0.45-0.55 s and 0.62-0.70 s across (a narrow and a long side, in
//             ratios 1.13-1.56), 0.8-1.3 s tall, standing.
// Across its upright axis every shape is at most 2 s wide (the box's diagonal is under 2 s), so the
// sampler's largest size bounds the width the hand must open to.
//
// Threading: pure functions (the Rng is the caller's).
#include <Eigen/Core>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/object_shape.hpp"
#include "seegrasp/sim/scene.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::expert {

// A shape of `kind` and size `size` (m, > 0) with proportions drawn from `rng` (a sphere draws
// nothing). Throws ConfigError for a bad size.
sim::ObjectShape draw_shape(sim::ObjectShape::Kind kind, double size, Rng& rng);

// The orientation of an object standing upright on `table` (its z along the table's normal),
// turned by `yaw` (rad) about that normal.
Eigen::Matrix3d upright_on(const sim::TableConfig& table, double yaw);
// How an object of `kind` rests on `table` turned by `yaw`: upright_on, and for a lying cylinder
// its axis (object z) laid level by a quarter turn about its x.
Eigen::Matrix3d rest_orientation(sim::ObjectShape::Kind kind, const sim::TableConfig& table,
                                 double yaw);

// The radius of the sphere whose grasp distance is `grasp_distance` (m) at `fov_deg`: the inverse
// of sim::grasp_distance. The expert's field scales its distances by the object's radius so that
// images agree with labels across sizes (expert_field.hpp); for another shape this is the size
// that makes the same image at the same distance.
double equivalent_radius(double grasp_distance, double fov_deg,
                         const vision::TargetImageConfig& target = {});

}  // namespace seegrasp::expert
