#pragma once
// The clutter scenario's neighbours (EvalConfig::clutter, private to seegrasp::eval): where they
// stand around the object at the start of an episode, and how far they were pushed at its end.
#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/eval/eval_config.hpp"
#include "seegrasp/sim/scene.hpp"

namespace seegrasp::eval::detail {

// Neighbours for `scene` (its table, its object at base_T_object), drawn from `rng`: each
// upright on the table, at rest, clear of the object and of one another (ClutterConfig). Their
// friction is drawn in [friction_min, friction_max].
std::vector<sim::Neighbour> draw_neighbours(const ClutterConfig& clutter,
                                            const sim::SceneConfig& scene,
                                            const Eigen::Isometry3d& base_T_object,
                                            double friction_min, double friction_max, Rng& rng);

// m: the farthest any neighbour's centre is from where it started (0 without neighbours).
double largest_neighbour_displacement(const std::vector<sim::Neighbour>& start,
                                      const std::vector<Eigen::Isometry3d>& now);

}  // namespace seegrasp::eval::detail
