#include "clutter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace seegrasp::eval::detail {

namespace {

constexpr int kPlacementTries = 64;
constexpr int kFootprintDirections = 16;

// The radius of the circle on the table that holds the shape's outline (its support along
// directions in the table plane; a box's corners fall between the sampled directions by at most
// 1 - cos(pi / 16), 2%).
double footprint_radius(const sim::ObjectShape& shape, const Eigen::Matrix3d& base_R_body,
                        const sim::TableAxes& t) {
  double r = 0.0;
  for (int k = 0; k < kFootprintDirections; ++k) {
    const double a = 2.0 * std::numbers::pi * k / kFootprintDirections;
    const Eigen::Vector3d d = std::cos(a) * t.u + std::sin(a) * t.v;
    r = std::max(r, shape.support(base_R_body.transpose() * d));
  }
  return r * 1.02;
}

// A ball, an upright can or a carton of the configured sizes.
sim::ObjectShape draw_shape(const ClutterConfig& c, Rng& rng) {
  switch (rng.below(3)) {
    case 0:
      return sim::ObjectShape::sphere(rng.uniform(c.size_min, c.size_max));
    case 1: {
      const double radius = rng.uniform(c.size_min, c.size_max);
      return sim::ObjectShape::cylinder(radius, rng.uniform(c.can_height_min, c.can_height_max));
    }
    default: {
      const double x = rng.uniform(c.size_min, c.size_max);
      const double y = rng.uniform(c.size_min, c.size_max);
      return sim::ObjectShape::box(
          Eigen::Vector3d(x, y, rng.uniform(c.carton_half_height_min, c.carton_half_height_max)));
    }
  }
}

struct Footprint {
  Eigen::Vector3d centre;  // on the table surface
  double radius;
};

}  // namespace

std::vector<sim::Neighbour> draw_neighbours(const ClutterConfig& clutter,
                                            const sim::SceneConfig& scene,
                                            const Eigen::Isometry3d& base_T_object,
                                            double friction_min, double friction_max, Rng& rng) {
  const sim::TableAxes t = sim::table_axes(scene.table);
  const Eigen::Vector3d p = base_T_object.translation();
  std::vector<Footprint> taken = {
      {p - t.n.dot(p - scene.table.pivot) * t.n,
       footprint_radius(scene.object, base_T_object.linear(), t)}};
  const int count =
      clutter.neighbours_min + static_cast<int>(rng.below(static_cast<std::uint64_t>(
                                   clutter.neighbours_max - clutter.neighbours_min + 1)));
  std::vector<sim::Neighbour> out;
  for (int i = 0; i < count; ++i) {
    sim::Neighbour n;
    n.shape = draw_shape(clutter, rng);
    // Upright on the table (its z along the normal), turned about it.
    const double yaw = rng.uniform(0.0, 2.0 * std::numbers::pi);
    Eigen::Matrix3d r;
    r.col(2) = t.n;
    r.col(0) = std::cos(yaw) * t.u + std::sin(yaw) * t.v;
    r.col(1) = t.n.cross(r.col(0));
    const sim::DensityRange density = sim::typical_density(n.shape.kind);
    n.material.mass = rng.uniform(density.min, density.max) * n.shape.volume();
    n.material.friction = rng.uniform(friction_min, friction_max);
    const Footprint& target = taken.front();
    const double radius = footprint_radius(n.shape, r, t);
    for (int attempt = 0; attempt < kPlacementTries; ++attempt) {
      const double bearing = rng.uniform(0.0, 2.0 * std::numbers::pi);
      const double distance = rng.uniform(clutter.distance_min, clutter.distance_max);
      const Eigen::Vector3d at =
          target.centre + distance * (std::cos(bearing) * t.u + std::sin(bearing) * t.v);
      const bool clear = std::all_of(taken.begin(), taken.end(), [&](const Footprint& f) {
        return (at - f.centre).norm() - f.radius - radius >= clutter.gap_min;
      });
      if (!clear) continue;
      n.base_T_neighbour = Eigen::Isometry3d::Identity();
      n.base_T_neighbour.linear() = r;
      n.base_T_neighbour.translation() = at + n.shape.support(-Eigen::Vector3d::UnitZ()) * t.n;
      taken.push_back({at, radius});
      out.push_back(n);
      break;
    }
  }
  return out;
}

double largest_neighbour_displacement(const std::vector<sim::Neighbour>& start,
                                      const std::vector<Eigen::Isometry3d>& now) {
  double largest = 0.0;
  for (std::size_t i = 0; i < start.size() && i < now.size(); ++i) {
    largest = std::max(largest, (now[i].translation() -
                                 start[i].base_T_neighbour.translation()).norm());
  }
  return largest;
}

}  // namespace seegrasp::eval::detail
