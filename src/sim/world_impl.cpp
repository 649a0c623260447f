#include "world_impl.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

// Mixing float headers with double libraries links silently and breaks (docs/simulation.md,
// pitfall 7).
static_assert(sizeof(btScalar) == 8,
              "seegrasp::sim needs Bullet built with BT_USE_DOUBLE_PRECISION");

namespace seegrasp::sim {

namespace detail {
btVector3 bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }

btQuaternion bt(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q(r);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}

Eigen::Isometry3d to_eigen(const btTransform& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const btMatrix3x3& b = t.getBasis();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = b[r][c];
  out.translation() = Eigen::Vector3d(t.getOrigin().x(), t.getOrigin().y(), t.getOrigin().z());
  return out;
}

btTransform to_bt(const Eigen::Isometry3d& t) {
  return btTransform(bt(Eigen::Matrix3d(t.linear())), bt(Eigen::Vector3d(t.translation())));
}

BodyFrame body_frame_of(const Link& link, bool movable) {
  BodyFrame b;
  if (link.inertial) {
    b.mass = link.inertial->mass;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(link.inertial->inertia);
    Eigen::Matrix3d p = eig.eigenvectors();
    if (p.determinant() < 0) p.col(2) = -p.col(2);
    b.in_link.linear() = p;
    b.in_link.translation() = link.inertial->com;
    b.principal_inertia = eig.eigenvalues().cwiseMax(0.0);
  } else if (movable) {
    b.mass = 1e-3;  // a massless moving link still needs a body: 1 g, documented
  }
  // Featherstone divides by the joint-space inertia: keep every principal moment positive.
  const double floor = std::max(1e-9, 1e-6 * b.principal_inertia.maxCoeff());
  b.principal_inertia = b.principal_inertia.cwiseMax(floor);
  return b;
}

}  // namespace detail

using detail::body_frame_of;
using detail::bt;
using detail::to_bt;

World::Impl::~Impl() {
  hand.reset();
  objects.reset();
  if (world) {
    for (std::size_t i = 0; i < limits.size(); ++i)
      if (limits[i] && limit_active[i]) world->removeMultiBodyConstraint(limits[i].get());
    for (auto& m : motors) world->removeMultiBodyConstraint(m.get());
    for (auto& c : colliders) world->removeCollisionObject(c.get());
    if (body) world->removeMultiBody(body.get());
  }
}

void World::Impl::build_bullet() {
  const detail::BodyTree tree = choose_bodies();
  make_multibody(tree);
  make_dynamics_world();
  // Every body needs a collider in the world, or its constraints get no island and the motors
  // do nothing (docs/simulation.md, pitfall 1). Filter mask 0: in the world, colliding with
  // nothing.
  add_collider(0, -1);
  const std::size_t nl = description->links().size();
  for (std::size_t k = 1; k < nl; ++k)
    if (bullet_of_link[k] >= 0) add_collider(static_cast<int>(k), bullet_of_link[k]);
  add_motors_and_limits();
  find_pinned_joints(tree.count);
  if (config.gripper == WorldConfig::Gripper::Physical) {
    const Joint& leader = description->joints()[finger_joint];
    hand = std::make_unique<detail::FrankaHand>(*world, *body, bullet_of_link[left_finger_link],
                                                bullet_of_link[right_finger_link], leader.lower,
                                                leader.upper, config.hand, dt);
    objects = std::make_unique<detail::PhysicalScene>(*world, config.contact, dt);
  }
}

detail::BodyTree World::Impl::choose_bodies() {
  const RobotDescription& d = *description;
  const std::size_t nl = d.links().size();
  bullet_of_link.assign(nl, -2);
  frames.resize(nl);
  // Which URDF links become Bullet bodies: the root, links with mass, and children of movable
  // joints. Massless frames on fixed joints (flange, TCP, camera) are folded into the parent.
  detail::BodyTree tree;
  tree.body_parent.assign(nl, -1);
  tree.from_body.assign(nl, Eigen::Isometry3d::Identity());
  bullet_of_link[0] = -1;
  frames[0] = body_frame_of(d.links()[0], false);
  for (std::size_t k = 1; k < nl; ++k) {
    const Joint& joint = d.joints()[d.links()[k].parent_joint];
    const int parent = joint.parent_link;
    const bool parent_has_body = bullet_of_link[parent] != -2;
    tree.body_parent[k] = parent_has_body ? parent : tree.body_parent[parent];
    tree.from_body[k] =
        (parent_has_body ? Eigen::Isometry3d::Identity() : tree.from_body[parent]) * joint.origin;
    if (d.links()[k].inertial || joint.movable()) {
      bullet_of_link[k] = tree.count++;
      frames[k] = body_frame_of(d.links()[k], joint.movable());
    }
  }
  return tree;
}

void World::Impl::make_multibody(const detail::BodyTree& tree) {
  const BodyFrame& base = frames[0];
  body = std::make_unique<btMultiBody>(tree.count, base.mass, bt(base.principal_inertia),
                                       /*fixedBase=*/true, /*canSleep=*/false);
  body->setBaseWorldTransform(to_bt(base.in_link));
  joint_of_bullet.assign(tree.count, -1);
  const std::size_t nl = description->links().size();
  for (std::size_t k = 1; k < nl; ++k) {
    if (bullet_of_link[k] >= 0) setup_link(k, tree);
  }
  body->finalizeMultiDof();
  // Bullet's defaults damp every link (0.04) and clamp joint speeds at 100 rad/s: neither
  // belongs in a velocity-tracking arm (docs/simulation.md, pitfall 4).
  body->setLinearDamping(0);
  body->setAngularDamping(0);
  body->setHasSelfCollision(false);
}

void World::Impl::setup_link(std::size_t k, const detail::BodyTree& tree) {
  const RobotDescription& d = *description;
  const int i = bullet_of_link[k];
  const int jidx = d.links()[k].parent_joint;
  const Joint& joint = d.joints()[jidx];
  joint_of_bullet[i] = jidx;
  const int pb = tree.body_parent[k];
  const BodyFrame& pf = frames[pb];
  const BodyFrame& cf = frames[k];
  const Eigen::Matrix3d pp = pf.in_link.linear(), pc = cf.in_link.linear();
  const Eigen::Matrix3d r_bk = tree.from_body[k].linear();  // child URDF frame in parent's
  // Bullet's conventions (btMultiBody::setup*): rotation taking parent-body vectors to
  // this body's frame at q = 0, the pivot offset in the parent body frame, the COM offset in
  // this body frame, and the axis in this body frame.
  const btQuaternion rot_parent_to_this =
      bt(Eigen::Matrix3d(pc.transpose() * r_bk.transpose() * pp));
  const btVector3 parent_com_to_pivot = bt(Eigen::Vector3d(
      pp.transpose() * (tree.from_body[k].translation() - pf.in_link.translation())));
  const btVector3 pivot_to_com = bt(Eigen::Vector3d(pc.transpose() * cf.in_link.translation()));
  const btVector3 axis = bt(Eigen::Vector3d(pc.transpose() * joint.axis));
  const int parent_index = bullet_of_link[pb];
  switch (joint.type) {
    case JointType::Revolute:
    case JointType::Continuous:
      body->setupRevolute(i, cf.mass, bt(cf.principal_inertia), parent_index, rot_parent_to_this,
                          axis, parent_com_to_pivot, pivot_to_com, true);
      break;
    case JointType::Prismatic:
      body->setupPrismatic(i, cf.mass, bt(cf.principal_inertia), parent_index, rot_parent_to_this,
                           axis, parent_com_to_pivot, pivot_to_com, true);
      break;
    case JointType::Fixed:
      body->setupFixed(i, cf.mass, bt(cf.principal_inertia), parent_index, rot_parent_to_this,
                       parent_com_to_pivot, pivot_to_com, true);
      break;
  }
}

void World::Impl::make_dynamics_world() {
  collision_config = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher = std::make_unique<btCollisionDispatcher>(collision_config.get());
  broadphase = std::make_unique<btDbvtBroadphase>();
  solver = std::make_unique<btMultiBodyConstraintSolver>();
  world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                     solver.get(), collision_config.get());
  world->setGravity(btVector3(0, 0, -config.gravity));
  world->getSolverInfo().m_numIterations = config.solver_iterations;
  world->addMultiBody(body.get());
}

void World::Impl::add_motors_and_limits() {
  const RobotDescription& d = *description;
  dof_bullet.resize(kin.dof());
  motors.resize(kin.dof());
  limits.resize(kin.dof());
  limit_active.assign(kin.dof(), false);
  for (int i = 0; i < kin.dof(); ++i) {
    const Joint& joint = d.joints()[kin.dof_joint(i)];
    const int b = bullet_of_link[joint.child_link];
    dof_bullet[i] = b;
    // No effort in the URDF: a strong motor rather than none.
    const double effort = joint.max_effort > 0 ? joint.max_effort : 1e4;
    motors[i] = std::make_unique<btMultiBodyJointMotor>(body.get(), b, 0, 0.0, effort * dt);
    world->addMultiBodyConstraint(motors[i].get());
    if (joint.type != JointType::Continuous) {
      limits[i] = std::make_unique<btMultiBodyJointLimitConstraint>(body.get(), b, joint.lower,
                                                                    joint.upper);
    }
  }
}

void World::Impl::find_pinned_joints(int bodies) {
  const RobotDescription& d = *description;
  const bool physical = config.gripper == WorldConfig::Gripper::Physical;
  for (int i = 0; i < bodies; ++i) {
    const int j = joint_of_bullet[i];
    const bool finger = physical && (d.joints()[j].child_link == left_finger_link ||
                                     d.joints()[j].child_link == right_finger_link);
    if (d.joints()[j].movable() && kin.joint_dof(j) < 0 && !finger) {
      pinned.push_back(Pinned{i, j});
    }
  }
}

void World::Impl::find_hand() {
  if (finger_joint < 0) {
    if (config.gripper == WorldConfig::Gripper::Physical) {
      throw ConfigError("WorldConfig.gripper = physical: expected a finger_joint");
    }
    return;
  }
  const auto& joints = description->joints();
  left_finger_link = joints[finger_joint].child_link;
  hand_link = joints[finger_joint].parent_link;
  for (const Joint& j : joints) {
    if (j.mimic && j.mimic->joint == finger_joint) right_finger_link = j.child_link;
  }
  if (right_finger_link < 0 && config.gripper == WorldConfig::Gripper::Physical) {
    throw ConfigError("WorldConfig.gripper = physical: finger joint '" + config.finger_joint +
                      "' has no mimicking second finger");
  }
}

std::pair<int, int> World::Impl::mount_joints() const {
  const auto& links = description->links();
  const int cam = links[camera_link].parent_joint, tcp = links[tcp_link].parent_joint;
  const auto& joints = description->joints();
  if (cam < 0 || tcp < 0 || joints[cam].movable() || joints[tcp].movable() ||
      joints[cam].parent_link != joints[tcp].parent_link) {
    return {-1, -1};
  }
  return {cam, tcp};
}

double World::Impl::initial_camera_reach() const {
  const auto [cam, tcp] = mount_joints();
  if (cam < 0) return 0.0;
  const auto& joints = description->joints();
  return (joints[tcp].origin.translation() - joints[cam].origin.translation()).norm();
}

void World::Impl::set_camera_reach(double reach) {
  check::positive("World::set_camera_reach", "reach", reach);
  const auto [cam, tcp] = mount_joints();
  if (cam < 0) {
    throw ConfigError("World::set_camera_reach: the camera link '" + config.camera_link +
                      "' and the TCP link '" + config.tcp_link +
                      "' are not fixed to the same link: the mount cannot be moved");
  }
  // The camera on the TCP's axis (its z), `reach` behind it, with the camera's own rotation.
  Eigen::Isometry3d origin = description->joints()[cam].origin;
  const Eigen::Isometry3d& tcp_origin = description->joints()[tcp].origin;
  origin.translation() = tcp_origin.translation() - reach * tcp_origin.linear().col(2);
  description =
      std::make_shared<const RobotDescription>(description->with_fixed_joint_origin(cam, origin));
  const JointVector q = kin.positions(state);
  kin = Kinematics(description, config.camera_link);
  controller = CartesianVelocityController(kin, kin.tip_link(), config.controller);
  kin.forward(q, state);
  camera_reach = reach;
}

void World::Impl::add_collider(int link, int bullet_index) {
  const Link& l = description->links()[link];
  auto compound = std::make_unique<btCompoundShape>();
  const Eigen::Isometry3d to_body = frames[link].in_link.inverse();
  for (const CollisionShape& s : l.collisions) {
    std::unique_ptr<btCollisionShape> shape;
    switch (s.type) {
      case CollisionShape::Type::Sphere:
        shape = std::make_unique<btSphereShape>(std::max(s.size.x(), 1e-4));
        break;
      case CollisionShape::Type::Box:
        shape = std::make_unique<btBoxShape>(bt(Eigen::Vector3d(0.5 * s.size.cwiseMax(2e-4))));
        break;
      case CollisionShape::Type::Cylinder:
        shape = std::make_unique<btCylinderShapeZ>(btVector3(std::max(s.size.x(), 1e-4),
                                                             std::max(s.size.x(), 1e-4),
                                                             std::max(0.5 * s.size.y(), 1e-4)));
        break;
    }
    compound->addChildShape(to_bt(to_body * s.origin), shape.get());
    shapes.push_back(std::move(shape));
  }
  if (l.collisions.empty()) {
    auto sphere = std::make_unique<btSphereShape>(0.005);
    compound->addChildShape(btTransform::getIdentity(), sphere.get());
    shapes.push_back(std::move(sphere));
  }
  auto collider = std::make_unique<btMultiBodyLinkCollider>(body.get(), bullet_index);
  collider->setCollisionShape(compound.get());
  shapes.push_back(std::move(compound));
  const bool finger = link == left_finger_link || link == right_finger_link;
  const bool touches =
      config.gripper == WorldConfig::Gripper::Physical && (finger || link == hand_link);
  if (touches) {
    // The hand and its fingers meet the object and what it rests on; the rest of the arm
    // collides with nothing.
    detail::set_role(*collider, link == left_finger_link    ? detail::ColliderRole::LeftFinger
                                : link == right_finger_link ? detail::ColliderRole::RightFinger
                                                            : detail::ColliderRole::HandBody);
    const ContactConfig& c = config.contact;
    collider->setFriction(finger ? c.pad_friction : c.hand_friction);
    if (finger) {
      collider->setSpinningFriction(c.pad_spinning_friction);
      if (c.friction_anchors) {
        collider->setCollisionFlags(collider->getCollisionFlags() |
                                    btCollisionObject::CF_HAS_FRICTION_ANCHOR);
      }
    }
    world->addCollisionObject(collider.get(), detail::kRobotGroup,
                              detail::kObjectGroup | detail::kSupportGroup |
                                  detail::kNeighbourGroup);
  } else {
    world->addCollisionObject(collider.get(), btBroadphaseProxy::DefaultFilter, 0);
  }
  if (bullet_index < 0) {
    body->setBaseCollider(collider.get());
  } else {
    body->getLink(bullet_index).m_collider = collider.get();
  }
  colliders.push_back(std::move(collider));
}

}  // namespace seegrasp::sim
