#include "physical_scene.hpp"

#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <algorithm>
#include <cmath>

#include "bullet_shapes.hpp"

namespace seegrasp::sim::detail {

namespace {

btVector3 bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }

btTransform bt(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  return btTransform(btQuaternion(q.x(), q.y(), q.z(), q.w()), bt(Eigen::Vector3d(t.translation())));
}

Eigen::Isometry3d eigen(const btTransform& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const btQuaternion q = t.getRotation();
  out.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  const btVector3& p = t.getOrigin();
  out.translation() = Eigen::Vector3d(p.x(), p.y(), p.z());
  return out;
}

// The table's tilt as a rotation: base z onto the surface normal, no turn about it.
Eigen::Matrix3d table_rotation(const TableConfig& table) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), table.normal())
      .toRotationMatrix();
}

// Slab under the table surface: large enough for every scene, thick enough never to be crossed.
constexpr double kSlabHalfSide = 0.8;      // m
constexpr double kSlabHalfThickness = 0.05;  // m
// Contact points farther apart than this carry no force (speculative points of the manifold).
constexpr double kTouchDistance = 1e-4;  // m

}  // namespace

PhysicalScene::PhysicalScene(btMultiBodyDynamicsWorld& world, const ContactConfig& contact,
                             double dt)
    : world_(world), contact_(contact), dt_(dt) {}

PhysicalScene::~PhysicalScene() { remove_bodies(); }

void PhysicalScene::remove_bodies() {
  if (object_) world_.removeRigidBody(object_.get());
  for (auto& s : supports_) world_.removeRigidBody(s.get());
  for (auto& n : neighbours_) world_.removeRigidBody(n.get());
  object_.reset();
  neighbours_.clear();
  supports_.clear();
  shapes_.clear();
  plate_ = nullptr;
}

btRigidBody* PhysicalScene::add_static(std::unique_ptr<btCollisionShape> shape,
                                       const btTransform& pose, bool kinematic) {
  btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape.get());
  info.m_startWorldTransform = pose;
  info.m_friction = contact_.table_friction;
  auto body = std::make_unique<btRigidBody>(info);
  set_role(*body, ColliderRole::Support);
  if (kinematic) {
    body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    // A sleeping kinematic body is skipped when Bullet derives its velocity: it would then slide
    // under the object without carrying it.
    body->setActivationState(DISABLE_DEACTIVATION);
    body->setInterpolationWorldTransform(pose);
  }
  world_.addRigidBody(body.get(), kSupportGroup, kRobotGroup | kObjectGroup | kNeighbourGroup);
  shapes_.push_back(std::move(shape));
  supports_.push_back(std::move(body));
  return supports_.back().get();
}

void PhysicalScene::reset(const PhysicalPlacement& p, double time) {
  remove_bodies();
  placement_ = p;
  time_zero_ = time;
  const Eigen::Vector3d n = p.table.normal();
  const Eigen::Matrix3d r_table = table_rotation(p.table);
  const Eigen::Vector3d centre = p.base_T_object.translation();
  object_start_ = centre;
  // The object's lowest point along the table normal: where it touches what it rests on.
  const double rest = p.shape.support(p.base_T_object.linear().transpose() * -n);
  const Eigen::Vector3d contact = centre - rest * n;

  // The table slab, its top through the table's pivot (lowered by the plate's thickness when a
  // plate runs in it).
  double recess = p.support.kind == SupportConfig::Kind::Plate ? p.support.plate_thickness : 0.0;
  Eigen::Isometry3d slab = Eigen::Isometry3d::Identity();
  slab.linear() = r_table;
  // Under the object, so the slab covers the whole work area around it.
  const Eigen::Vector3d surface_under = contact - n.dot(contact - p.table.pivot) * n;
  slab.translation() = surface_under - (recess + kSlabHalfThickness) * n;
  add_static(std::make_unique<btBoxShape>(btVector3(kSlabHalfSide, kSlabHalfSide,
                                                    kSlabHalfThickness)),
             bt(slab), false);

  switch (p.support.kind) {
    case SupportConfig::Kind::Table:
      break;
    case SupportConfig::Kind::Pedestal: {
      // From the table surface up to the object's underside (gravity is along base -z).
      const double top = centre.z() - p.shape.support(p.base_T_object.linear().transpose() *
                                                      -Eigen::Vector3d::UnitZ());
      const double bottom = p.table.ball_resting_at(centre.x(), centre.y(), 0.0).z();
      const double half = std::max(0.5 * (top - bottom), 1e-3);
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = Eigen::Vector3d(centre.x(), centre.y(), top - half);
      add_static(std::make_unique<btCylinderShapeZ>(
                     btVector3(p.support.pedestal_radius, p.support.pedestal_radius, half)),
                 bt(pose), false);
      break;
    }
    case SupportConfig::Kind::Plate: {
      const double half = 0.5 * p.support.plate_thickness;
      plate_start_ = Eigen::Isometry3d::Identity();
      plate_start_.linear() = r_table;
      plate_start_.translation() = contact - half * n;
      const double side = 0.5 * p.support.plate_side;
      plate_ = add_static(std::make_unique<btBoxShape>(btVector3(side, side, half)),
                          bt(plate_start_), true);
      break;
    }
  }

  object_ = make_dynamic(p.shape, p.material, p.base_T_object, ColliderRole::Object);
  // Moving with its plate from the first step, not slipping to catch up.
  Eigen::Vector3d v0 = Eigen::Vector3d::Zero();
  if (plate_) v0 = (carried_start(time + 1e-3) - carried_start(time - 1e-3)) / 2e-3;
  object_->setLinearVelocity(bt(v0));
  if (plate_) plate_->setLinearVelocity(bt(v0));
  constexpr int kTouchesObjects = kRobotGroup | kSupportGroup | kObjectGroup | kNeighbourGroup;
  world_.addRigidBody(object_.get(), kObjectGroup, kTouchesObjects);
  for (const Neighbour& n : p.neighbours) {
    neighbours_.push_back(
        make_dynamic(n.shape, n.material, n.base_T_neighbour, ColliderRole::Neighbour));
    world_.addRigidBody(neighbours_.back().get(), kNeighbourGroup, kTouchesObjects);
  }
  report_ = ContactReport{};
}

std::unique_ptr<btRigidBody> PhysicalScene::make_dynamic(const ObjectShape& shape,
                                                         const ObjectMaterial& material,
                                                         const Eigen::Isometry3d& pose,
                                                         ColliderRole role) {
  // Exact inertia of the uniform solid (Bullet would estimate it from the bounding box).
  std::unique_ptr<btConvexShape> collider = make_collision_shape(shape, contact_.collision_margin);
  const double mass = material.mass;
  btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, collider.get(),
                                                bt(Eigen::Vector3d(mass * shape.inertia_per_kg())));
  info.m_startWorldTransform = bt(pose);
  info.m_friction = material.friction;
  info.m_rollingFriction = material.rolling_friction;
  info.m_spinningFriction = material.spinning_friction;
  info.m_restitution = 0.0;
  info.m_linearDamping = 0.0;
  info.m_angularDamping = 0.0;
  auto body = std::make_unique<btRigidBody>(info);
  set_role(*body, role);
  body->setActivationState(DISABLE_DEACTIVATION);
  shapes_.push_back(std::move(collider));
  return body;
}

std::vector<Eigen::Isometry3d> PhysicalScene::base_T_neighbours() const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(neighbours_.size());
  for (const auto& n : neighbours_) poses.push_back(eigen(n->getWorldTransform()));
  return poses;
}

Eigen::Vector3d PhysicalScene::carried_start(double time) const {
  if (placement_.support.kind != SupportConfig::Kind::Plate) return object_start_;
  return object_start_ + placement_.path.position(time) - placement_.path.position(time_zero_);
}

void PhysicalScene::before_step(double time_after) {
  if (!plate_) return;
  Eigen::Isometry3d pose = plate_start_;
  pose.translation() += carried_start(time_after) - object_start_;
  plate_->setWorldTransform(bt(pose));
}

void PhysicalScene::after_step() {
  report_ = ContactReport{};
  btDispatcher* dispatcher = world_.getDispatcher();
  const int manifolds = dispatcher->getNumManifolds();
  for (int i = 0; i < manifolds; ++i) {
    const btPersistentManifold* m = dispatcher->getManifoldByIndexInternal(i);
    ColliderRole a = role_of(*m->getBody0()), b = role_of(*m->getBody1());
    if (a > b) std::swap(a, b);
    double force = 0.0;
    for (int k = 0; k < m->getNumContacts(); ++k) {
      const btManifoldPoint& pt = m->getContactPoint(k);
      if (pt.getDistance() <= kTouchDistance && pt.getAppliedImpulse() > 0) {
        force += pt.getAppliedImpulse() / dt_;
      }
    }
    if (force == 0.0) continue;
    const bool robot = a == ColliderRole::LeftFinger || a == ColliderRole::RightFinger ||
                       a == ColliderRole::HandBody;
    if (b == ColliderRole::Neighbour && robot) report_.robot_neighbour_force += force;
    if (b == ColliderRole::Object) {
      if (a == ColliderRole::LeftFinger) report_.left_pad_force += force;
      if (a == ColliderRole::RightFinger) report_.right_pad_force += force;
      if (a == ColliderRole::HandBody) report_.hand_object_force += force;
    } else if (b == ColliderRole::Support) {
      if (robot) report_.robot_support_force += force;
      if (a == ColliderRole::Object) report_.object_support_force += force;
    }
  }
}

Eigen::Isometry3d PhysicalScene::base_T_object() const {
  return object_ ? eigen(object_->getWorldTransform()) : placement_.base_T_object;
}

Eigen::Vector3d PhysicalScene::object_velocity() const {
  if (!object_) return Eigen::Vector3d::Zero();
  const btVector3& v = object_->getLinearVelocity();
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}

}  // namespace seegrasp::sim::detail
