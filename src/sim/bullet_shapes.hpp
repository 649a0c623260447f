#pragma once
// Bullet collision shapes of the grasped objects (object_shape.hpp). Private to seegrasp::sim.
//
//   sphere    btSphereShape (Bullet's margin is the radius itself: exact);
//   apple     EllipsoidShape below: an exact ellipsoid through its support function;
//   cylinder  btCylinderShapeZ, box btBoxShape: exact, their margin lies inside the true surface.
// Every shape's surface is the true one (margins never grow a body), so a resting object's centre
// sits exactly its support distance above the table.
#include <btBulletCollisionCommon.h>

#include <memory>

#include "seegrasp/sim/object_shape.hpp"

namespace seegrasp::sim::detail {

// A solid ellipsoid with semi-axes (a, b, c) along its local axes. Its support point in direction
// d is S^2 d / |S d| (S = diag(a, b, c)); Bullet's collision margin is taken off along d (the inner
// parallel body), then added back by GJK, so contacts lie on the true surface as long as the
// margin stays below the smallest radius of curvature (c^2 / a for a > b > c).
class EllipsoidShape final : public btConvexInternalShape {
 public:
  EllipsoidShape(const btVector3& semi_axes, btScalar margin);

  btVector3 localGetSupportingVertexWithoutMargin(const btVector3& direction) const override;
  void batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* directions,
                                                         btVector3* out,
                                                         int count) const override;
  void calculateLocalInertia(btScalar mass, btVector3& inertia) const override;
  const char* getName() const override { return "seegrasp::Ellipsoid"; }
  // No preferred directions: EPA searches from the support function alone.
  int getNumPreferredPenetrationDirections() const override { return 0; }
  void getPreferredPenetrationDirection(int, btVector3&) const override {}

 private:
  btVector3 semi_axes_;
};

// The shape's collider. `margin` (m) is Bullet's collision margin for the shapes that take one
// (capped at a fifth of the smallest half extent); the sphere ignores it.
std::unique_ptr<btConvexShape> make_collision_shape(const ObjectShape& shape, double margin);

}  // namespace seegrasp::sim::detail
