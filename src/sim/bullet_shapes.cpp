#include "bullet_shapes.hpp"

#include <algorithm>
#include <cmath>

namespace seegrasp::sim::detail {

EllipsoidShape::EllipsoidShape(const btVector3& semi_axes, btScalar margin)
    : semi_axes_(semi_axes) {
  m_shapeType = CUSTOM_CONVEX_SHAPE_TYPE;
  setMargin(margin);
}

btVector3 EllipsoidShape::localGetSupportingVertexWithoutMargin(const btVector3& direction) const {
  const btVector3 scaled = direction * semi_axes_;  // S d
  const btScalar length = scaled.length();
  if (length < SIMD_EPSILON) return btVector3(0, 0, 0);
  const btVector3 surface = scaled * semi_axes_ / length;  // S^2 d / |S d|
  const btScalar norm = direction.length();
  return surface - direction * (getMargin() / norm);
}

void EllipsoidShape::batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* directions,
                                                                       btVector3* out,
                                                                       int count) const {
  for (int i = 0; i < count; ++i) out[i] = localGetSupportingVertexWithoutMargin(directions[i]);
}

void EllipsoidShape::calculateLocalInertia(btScalar mass, btVector3& inertia) const {
  const btVector3 s = semi_axes_ * semi_axes_;
  inertia = btVector3(s.y() + s.z(), s.x() + s.z(), s.x() + s.y()) * (mass / 5.0);
}

std::unique_ptr<btConvexShape> make_collision_shape(const ObjectShape& shape, double margin) {
  const Eigen::Vector3d& h = shape.half_extents;
  const btVector3 half(h.x(), h.y(), h.z());
  const double m = std::min(margin, 0.2 * h.minCoeff());
  std::unique_ptr<btConvexShape> out;
  switch (shape.kind) {
    case ObjectShape::Kind::Sphere:
      return std::make_unique<btSphereShape>(h.x());
    case ObjectShape::Kind::Apple: {
      // Below the smallest radius of curvature of the surface, min(h)^2 / max(h).
      const double curvature = h.minCoeff() * h.minCoeff() / h.maxCoeff();
      return std::make_unique<EllipsoidShape>(half, std::min(m, 0.5 * curvature));
    }
    case ObjectShape::Kind::Cylinder:
    case ObjectShape::Kind::LyingCylinder:
      out = std::make_unique<btCylinderShapeZ>(half);
      break;
    case ObjectShape::Kind::Box:
      out = std::make_unique<btBoxShape>(half);
      break;
  }
  // Box and cylinder keep their true size: their margin is taken from inside.
  out->setMargin(m);
  return out;
}

}  // namespace seegrasp::sim::detail
