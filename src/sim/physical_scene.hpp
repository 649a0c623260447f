#pragma once
// The grasped object as a dynamic rigid body, what it rests on, and the contacts between them and
// the hand (private to seegrasp::sim; World owns one in physical mode).
//
// Collision groups: the hand and finger colliders (kRobotGroup) touch the object, the
// neighbours and the supports; the object and the neighbours touch the hand, the supports and one
// another; the supports touch the hand, the object and the neighbours; the rest of the arm touches
// nothing. Colliders are told apart in the contact report by
// their user index (ColliderRole).
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "seegrasp/sim/grasp_state.hpp"
#include "seegrasp/sim/object_shape.hpp"
#include "seegrasp/sim/physics_config.hpp"
#include "seegrasp/sim/scene.hpp"

namespace seegrasp::sim::detail {

inline constexpr int kRobotGroup = 1 << 6;
inline constexpr int kObjectGroup = 1 << 7;
inline constexpr int kSupportGroup = 1 << 8;
inline constexpr int kNeighbourGroup = 1 << 9;

// What a collider is to the contact report, kept in btCollisionObject's user index (Bullet's -1,
// the default, is Other).
enum class ColliderRole : int { Other = -1, LeftFinger = 1, RightFinger, HandBody, Object, Support,
                               Neighbour };

inline void set_role(btCollisionObject& collider, ColliderRole role) {
  collider.setUserIndex(static_cast<int>(role));
}
inline ColliderRole role_of(const btCollisionObject& collider) {
  return static_cast<ColliderRole>(collider.getUserIndex());
}

// Where everything starts: the object's pose and velocity, what carries it.
struct PhysicalPlacement {
  ObjectShape shape;
  ObjectMaterial material;
  Eigen::Isometry3d base_T_object = Eigen::Isometry3d::Identity();
  SupportConfig support;
  TableConfig table;
  ObjectPath path;  // the plate's motion (its displacement from path(time) at reset)
  std::vector<Neighbour> neighbours{};
};

class PhysicalScene {
 public:
  PhysicalScene(btMultiBodyDynamicsWorld& world, const ContactConfig& contact, double dt);
  ~PhysicalScene();
  PhysicalScene(const PhysicalScene&) = delete;
  PhysicalScene& operator=(const PhysicalScene&) = delete;

  // Replaces the object and supports and puts them at rest (the object moving with its plate)
  // at world time `time`.
  void reset(const PhysicalPlacement& placement, double time);
  // Before the physics step that ends at `time_after`: moves the plate to its pose then (Bullet
  // derives the plate's velocity from the change, so friction carries the object along).
  void before_step(double time_after);
  // After the step: the contact report.
  void after_step();

  Eigen::Isometry3d base_T_object() const;
  Eigen::Vector3d object_velocity() const;  // m/s, base frame
  // Where the support carries the object's start point at time t (the plate's displacement; a
  // fixed support: the start), base frame.
  Eigen::Vector3d carried_start(double time) const;
  const ContactReport& contacts() const { return report_; }
  bool has_object() const { return object_ != nullptr; }
  // The neighbours' poses now, in the order of PhysicalPlacement::neighbours (base frame).
  std::vector<Eigen::Isometry3d> base_T_neighbours() const;

 private:
  void remove_bodies();
  btRigidBody* add_static(std::unique_ptr<btCollisionShape> shape, const btTransform& pose,
                          bool kinematic);
  // A dynamic body of `shape` and `material` (exact inertia of its uniform solid) at `pose`.
  std::unique_ptr<btRigidBody> make_dynamic(const ObjectShape& shape,
                                            const ObjectMaterial& material,
                                            const Eigen::Isometry3d& pose, ColliderRole role);

  btMultiBodyDynamicsWorld& world_;
  ContactConfig contact_;
  double dt_;
  PhysicalPlacement placement_;
  Eigen::Vector3d object_start_ = Eigen::Vector3d::Zero();
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btRigidBody>> supports_;
  std::unique_ptr<btRigidBody> object_;
  std::vector<std::unique_ptr<btRigidBody>> neighbours_;
  btRigidBody* plate_ = nullptr;
  Eigen::Isometry3d plate_start_ = Eigen::Isometry3d::Identity();
  double time_zero_ = 0.0;
  ContactReport report_;
};

}  // namespace seegrasp::sim::detail
