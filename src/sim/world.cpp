#include "seegrasp/sim/world.hpp"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "franka_hand.hpp"
#include "physical_scene.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

// Mixing float headers with double libraries links silently and breaks (reference notes §2.4.7).
static_assert(sizeof(btScalar) == 8,
              "seegrasp::sim needs Bullet built with BT_USE_DOUBLE_PRECISION");

namespace seegrasp::sim {

void WorldConfig::validate() const {
  constexpr const char* where = "WorldConfig";
  check::in_range(where, "physics_rate_hz", physics_rate_hz, 50.0, 10000.0);
  if (substeps_per_tick < 1 || substeps_per_tick > 100) {
    check::fail(where, "substeps_per_tick", substeps_per_tick, "an integer in [1, 100]");
  }
  if (solver_iterations < 1 || solver_iterations > 1000) {
    check::fail(where, "solver_iterations", solver_iterations, "an integer in [1, 1000]");
  }
  check::non_negative(where, "gravity", gravity);
  if (camera_link.empty()) check::fail(where, "camera_link", "\"\"", "a link name");
  if (tcp_link.empty()) check::fail(where, "tcp_link", "\"\"", "a link name");
  camera.validate();
  controller.validate();
  target.validate();
  hand.validate();
  contact.validate();
}

namespace {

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

// Bullet wants a diagonal inertia in the body frame: the body frame of a link is its COM with
// the tensor's principal axes (what Bullet's own URDF importer does), as a proper rotation.
struct BodyFrame {
  Eigen::Isometry3d in_link = Eigen::Isometry3d::Identity();  // body frame in the URDF link frame
  Eigen::Vector3d principal_inertia = Eigen::Vector3d::Zero();
  double mass = 0.0;
};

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

}  // namespace

struct World::Impl {
  std::shared_ptr<const RobotDescription> description;
  WorldConfig config;
  SceneConfig scene;
  Kinematics kin;
  CartesianVelocityController controller;
  PinholeCamera camera;
  int camera_link = 0, tcp_link = 0;
  int finger_joint = -1;  // the finger leader joint or -1
  // The links the physical gripper's contacts are reported for (-1: none).
  int left_finger_link = -1, right_finger_link = -1, hand_link = -1;
  double dt = 0.004;      // s, one physics step
  double time = 0.0;
  long ticks = 0;
  long physics_steps = 0;
  double finger_width = 0.0;
  KinematicState state;
  Eigen::Matrix3d held = Eigen::Matrix3d::Identity();
  double camera_reach = 0.0;  // m, camera to TCP along the hand's axis
  // The stopping distance for the current object and held orientation, computed when first asked
  // (a hull shape's takes a root search).
  mutable double grasp_distance = -1.0;
  // Physical gripper: the hand, the object and its support (null with the virtual gripper).
  std::unique_ptr<detail::FrankaHand> hand;
  std::unique_ptr<detail::PhysicalScene> objects;
  GripperState virtual_gripper;
  ContactReport no_contacts;
  JointVector qd_command;
  Jacobian jacobian_scratch;

  // Bullet. Declared in construction order; the destructor tears down in reverse explicitly.
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btMultiBody> body;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyJointMotor>> motors;  // by DOF
  // By DOF (null for continuous joints). A limit constraint is in the world only while its joint
  // is within kLimitActivation of a limit: far from the limits its two solver rows would cost
  // time and do nothing (the controller brakes well before the limit anyway).
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::vector<bool> limit_active;
  static constexpr double kLimitActivation = 0.15;  // rad (or m)
  // Movable joints that are not DOFs (the fingers): pinned to their set positions before and
  // after every physics step, with no motor and no solver rows.
  struct Pinned {
    int bullet_link;
    int joint;
  };
  std::vector<Pinned> pinned;
  btAlignedObjectArray<btQuaternion> scratch_q;  // reused by forwardKinematics (no allocation)
  btAlignedObjectArray<btVector3> scratch_m;

  std::vector<int> bullet_of_link;   // URDF link -> Bullet link (-1 base, -2 no body)
  std::vector<int> joint_of_bullet;  // Bullet link -> URDF joint
  std::vector<BodyFrame> frames;     // by URDF link
  std::vector<int> dof_bullet;       // DOF -> Bullet link

  Impl(const RobotDescription& robot, const WorldConfig& cfg, const SceneConfig& sc)
      : description(std::make_shared<const RobotDescription>(robot)),
        config((cfg.validate(), cfg)),
        scene((sc.validate(), sc)),
        kin(description, cfg.camera_link),
        controller(kin, kin.tip_link(), cfg.controller),
        camera(cfg.camera) {
    camera_link = kin.tip_link();
    tcp_link = description->link_index(config.tcp_link);
    if (!config.finger_joint.empty()) finger_joint = description->joint_index(config.finger_joint);
    find_hand();
    camera_reach = initial_camera_reach();
    dt = 1.0 / config.physics_rate_hz;
    state = kin.make_state();
    check_start(scene.start_q);
    build_bullet();
    qd_command.setZero(kin.dof());
  }

  ~Impl() {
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

  void check_start(const Eigen::VectorXd& q) const {
    if (q.size() != kin.dof()) {
      std::ostringstream out;
      out << "SceneConfig.start_q has " << q.size() << " entries, expected " << kin.dof()
          << " for robot '" << description->name() << "'";
      throw ConfigError(out.str());
    }
  }

  void build_bullet() {
    const RobotDescription& d = *description;
    const std::size_t nl = d.links().size();
    bullet_of_link.assign(nl, -2);
    frames.resize(nl);
    // Which URDF links become Bullet bodies: the root, links with mass, and children of movable
    // joints. Massless frames on fixed joints (flange, TCP, camera) are folded into the parent.
    std::vector<int> body_parent(nl, -1);  // nearest bodied ancestor
    std::vector<Eigen::Isometry3d> from_body(
        nl, Eigen::Isometry3d::Identity());  // its URDF frame -> this
    int count = 0;
    bullet_of_link[0] = -1;
    frames[0] = body_frame_of(d.links()[0], false);
    for (std::size_t k = 1; k < nl; ++k) {
      const Joint& joint = d.joints()[d.links()[k].parent_joint];
      const int parent = joint.parent_link;
      const bool parent_has_body = bullet_of_link[parent] != -2;
      body_parent[k] = parent_has_body ? parent : body_parent[parent];
      from_body[k] =
          (parent_has_body ? Eigen::Isometry3d::Identity() : from_body[parent]) * joint.origin;
      if (d.links()[k].inertial || joint.movable()) {
        if (!joint.movable() || true) bullet_of_link[k] = count++;
        frames[k] = body_frame_of(d.links()[k], joint.movable());
      }
    }
    const BodyFrame& base = frames[0];
    body = std::make_unique<btMultiBody>(count, base.mass, bt(base.principal_inertia),
                                         /*fixedBase=*/true, /*canSleep=*/false);
    body->setBaseWorldTransform(to_bt(base.in_link));
    joint_of_bullet.assign(count, -1);
    for (std::size_t k = 1; k < nl; ++k) {
      const int i = bullet_of_link[k];
      if (i < 0) continue;
      const int jidx = d.links()[k].parent_joint;
      const Joint& joint = d.joints()[jidx];
      joint_of_bullet[i] = jidx;
      const int pb = body_parent[k];
      const BodyFrame& pf = frames[pb];
      const BodyFrame& cf = frames[k];
      const Eigen::Matrix3d pp = pf.in_link.linear(), pc = cf.in_link.linear();
      const Eigen::Matrix3d r_bk = from_body[k].linear();  // child URDF frame in parent URDF frame
      // Bullet's conventions (btMultiBody::setup*): rotation taking parent-body vectors to
      // this body's frame at q = 0, the pivot offset in the parent body frame, the COM offset in
      // this body frame, and the axis in this body frame.
      const btQuaternion rot_parent_to_this =
          bt(Eigen::Matrix3d(pc.transpose() * r_bk.transpose() * pp));
      const btVector3 parent_com_to_pivot = bt(Eigen::Vector3d(
          pp.transpose() * (from_body[k].translation() - pf.in_link.translation())));
      const btVector3 pivot_to_com = bt(Eigen::Vector3d(pc.transpose() * cf.in_link.translation()));
      const btVector3 axis = bt(Eigen::Vector3d(pc.transpose() * joint.axis));
      const int parent_index = bullet_of_link[pb];
      switch (joint.type) {
        case JointType::Revolute:
        case JointType::Continuous:
          body->setupRevolute(i, cf.mass, bt(cf.principal_inertia), parent_index,
                              rot_parent_to_this, axis, parent_com_to_pivot, pivot_to_com, true);
          break;
        case JointType::Prismatic:
          body->setupPrismatic(i, cf.mass, bt(cf.principal_inertia), parent_index,
                               rot_parent_to_this, axis, parent_com_to_pivot, pivot_to_com, true);
          break;
        case JointType::Fixed:
          body->setupFixed(i, cf.mass, bt(cf.principal_inertia), parent_index, rot_parent_to_this,
                           parent_com_to_pivot, pivot_to_com, true);
          break;
      }
    }
    body->finalizeMultiDof();
    // Bullet's defaults damp every link (0.04) and clamp joint speeds at 100 rad/s: neither
    // belongs in a velocity-tracking arm (reference notes §2.4.4).
    body->setLinearDamping(0);
    body->setAngularDamping(0);
    body->setHasSelfCollision(false);

    collision_config = std::make_unique<btDefaultCollisionConfiguration>();
    dispatcher = std::make_unique<btCollisionDispatcher>(collision_config.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    solver = std::make_unique<btMultiBodyConstraintSolver>();
    world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                       solver.get(), collision_config.get());
    world->setGravity(btVector3(0, 0, -config.gravity));
    world->getSolverInfo().m_numIterations = config.solver_iterations;
    world->addMultiBody(body.get());

    // Every body needs a collider in the world, or its constraints get no island and the motors
    // do nothing (reference notes §2.4.1). Filter mask 0: in the world, colliding with nothing.
    add_collider(0, -1);
    for (std::size_t k = 1; k < nl; ++k)
      if (bullet_of_link[k] >= 0) add_collider(static_cast<int>(k), bullet_of_link[k]);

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
    const bool physical = config.gripper == WorldConfig::Gripper::Physical;
    for (int i = 0; i < count; ++i) {
      const int j = joint_of_bullet[i];
      const bool finger = physical && (d.joints()[j].child_link == left_finger_link ||
                                       d.joints()[j].child_link == right_finger_link);
      if (d.joints()[j].movable() && kin.joint_dof(j) < 0 && !finger) {
        pinned.push_back(Pinned{i, j});
      }
    }
    if (physical) {
      const Joint& leader = d.joints()[finger_joint];
      hand = std::make_unique<detail::FrankaHand>(
          *world, *body, bullet_of_link[left_finger_link], bullet_of_link[right_finger_link],
          leader.lower, leader.upper, config.hand, dt);
      objects = std::make_unique<detail::PhysicalScene>(*world, config.contact, dt);
    }
  }

  // The fingers (the leader finger joint's child and its mimic's) and the hand they hang on.
  void find_hand() {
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

  // The fixed joints carrying the camera and the TCP, which must hang on the same link.
  std::pair<int, int> mount_joints() const {
    const auto& links = description->links();
    const int cam = links[camera_link].parent_joint, tcp = links[tcp_link].parent_joint;
    const auto& joints = description->joints();
    if (cam < 0 || tcp < 0 || joints[cam].movable() || joints[tcp].movable() ||
        joints[cam].parent_link != joints[tcp].parent_link) {
      return {-1, -1};
    }
    return {cam, tcp};
  }

  double initial_camera_reach() const {
    const auto [cam, tcp] = mount_joints();
    if (cam < 0) return 0.0;
    const auto& joints = description->joints();
    return (joints[tcp].origin.translation() - joints[cam].origin.translation()).norm();
  }

  void set_camera_reach(double reach) {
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
    description = std::make_shared<const RobotDescription>(
        description->with_fixed_joint_origin(cam, origin));
    const JointVector q = kin.positions(state);
    kin = Kinematics(description, config.camera_link);
    controller = CartesianVelocityController(kin, kin.tip_link(), config.controller);
    kin.forward(q, state);
    camera_reach = reach;
  }

  // Puts each limit constraint into the world when its joint nears a limit, and out again.
  void update_limits(const JointVector& q) {
    for (int i = 0; i < kin.dof(); ++i) {
      if (!limits[i]) continue;
      const bool near = std::min(q[i] - kin.lower()[i], kin.upper()[i] - q[i]) < kLimitActivation;
      if (near && !limit_active[i]) world->addMultiBodyConstraint(limits[i].get());
      if (!near && limit_active[i]) world->removeMultiBodyConstraint(limits[i].get());
      limit_active[i] = near;
    }
  }

  // Joint torques that hold every body against gravity (tau = sum J_com^T m g over the bodies),
  // from our kinematics at the current state. A real Franka compensates gravity in its own
  // controller; here it keeps the velocity motors from spending their solver iterations on it.
  void apply_gravity_compensation() {
    if (!config.gravity_compensation || config.gravity == 0) return;
    const Eigen::Vector3d up_force(0, 0, config.gravity);
    JointVector tau = JointVector::Zero(kin.dof());
    const std::size_t nl = description->links().size();
    for (std::size_t k = 0; k < nl; ++k) {
      if (bullet_of_link[k] < 0 || frames[k].mass <= 0) continue;
      kin.jacobian(state, static_cast<int>(k), frames[k].in_link.translation(), jacobian_scratch);
      tau.noalias() += jacobian_scratch.topRows<3>().transpose() * (frames[k].mass * up_force);
    }
    for (int i = 0; i < kin.dof(); ++i) body->addJointTorque(dof_bullet[i], tau[i]);
  }

  void pin_off_chain_joints() {
    for (const Pinned& p : pinned) {
      body->setJointPos(p.bullet_link, state.joint_positions[p.joint]);
      body->setJointVel(p.bullet_link, 0.0);
    }
  }

  void add_collider(int link, int bullet_index) {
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
    const bool touches = config.gripper == WorldConfig::Gripper::Physical &&
                         (finger || link == hand_link);
    if (touches) {
      // The hand and its fingers meet the object and what it rests on; the rest of the arm
      // collides with nothing.
      collider->setUserIndex(link == left_finger_link    ? detail::kLeftFinger
                             : link == right_finger_link ? detail::kRightFinger
                                                         : detail::kHandBody);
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
                                detail::kObjectGroup | detail::kSupportGroup);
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

  // After any direct change of joint positions: refresh the link transforms and move the
  // colliders with them (reference notes §2.4.2).
  void sync_bullet() {
    body->forwardKinematics(scratch_q, scratch_m);
    body->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
  }

  void read_state() {
    JointVector q(kin.dof());
    for (int i = 0; i < kin.dof(); ++i) q[i] = body->getJointPos(dof_bullet[i]);
    if (hand) {
      // The fingers are simulated: our kinematics takes their positions from Bullet.
      finger_width = hand->width();
      const Joint& leader = description->joints()[finger_joint];
      kin.set_off_chain_position(state, finger_joint,
                                 std::clamp(0.5 * finger_width, leader.lower, leader.upper));
    }
    kin.forward(q, state);
  }

  JointVector read_qd() const {
    JointVector qd(kin.dof());
    for (int i = 0; i < kin.dof(); ++i) qd[i] = body->getJointVel(dof_bullet[i]);
    return qd;
  }

  void set_fingers(double width) {
    finger_width = width;
    if (finger_joint < 0) return;
    const Joint& leader = description->joints()[finger_joint];
    const double each = std::clamp(0.5 * width, leader.lower, leader.upper);
    finger_width = 2.0 * each;
    kin.set_off_chain_position(state, finger_joint, each);
    if (hand) hand->reset(finger_width);
  }

  void reset(const JointVectorRef& q_in, double t) {
    kin.check_positions(q_in, "World::reset: q");
    check::finite("World::reset", "time", t);
    const JointVector q = kin.clamp_to_limits(q_in);
    for (int i = 0; i < body->getNumLinks(); ++i) body->setJointVel(i, 0.0);
    for (int i = 0; i < kin.dof(); ++i) body->setJointPos(dof_bullet[i], q[i]);
    set_fingers(finger_width);
    kin.forward(q, state);  // mimic followers get their positions for pinning
    pin_off_chain_joints();
    sync_bullet();
    read_state();
    if (objects) {
      detail::PhysicalPlacement p;
      p.shape = scene.object;
      p.material = scene.material;
      p.base_T_object.linear() = scene.base_R_object;
      p.base_T_object.translation() = scene.path.position(t);
      p.support = scene.support;
      p.table = scene.table;
      p.path = scene.path;
      objects->reset(p, t);
    }
    grasp_distance = -1.0;
    update_limits(kin.positions(state));
    held = state.base_T_link[camera_link].linear();
    time = t;
    ticks = 0;
    physics_steps = 0;
    qd_command.setZero(kin.dof());
  }

  // Admissible joint velocities for raw joint commands: the same bounds as the controller's.
  JointVector bound_joint_velocities(const JointVector& qd_in) const {
    JointVector lo, hi;
    joint_velocity_bounds(kin, kin.positions(state), config.controller, dt, lo, hi);
    JointVector qd = qd_in;
    for (int i = 0; i < kin.dof(); ++i) {
      qd[i] = std::clamp(qd[i], std::min(lo[i], 0.0), std::max(hi[i], 0.0));
    }
    return qd;
  }

  void physics_step(const JointVector& qd) {
    qd_command = qd;
    for (int i = 0; i < kin.dof(); ++i) motors[i]->setVelocityTarget(qd[i], 1.0);
    update_limits(kin.positions(state));
    pin_off_chain_joints();
    if (hand) {
      hand->before_step();
      objects->before_step(time + dt);
    }
    apply_gravity_compensation();      // Bullet clears applied torques after every step
    world->stepSimulation(dt, 0, dt);  // exactly one step of dt (reference notes §2.4.6)
    pin_off_chain_joints();
    if (hand) {
      hand->after_step();
      objects->after_step();
    }
    time += dt;
    ++physics_steps;
    read_state();
  }

  double tracking_error() const {
    const JointVector qd = read_qd();
    double worst = 0.0;
    for (int i = 0; i < kin.dof(); ++i) worst = std::max(worst, std::abs(qd[i] - qd_command[i]));
    return worst;
  }
};

World::World(const RobotDescription& robot, const WorldConfig& config, const SceneConfig& scene)
    : impl_(std::make_unique<Impl>(robot, config, scene)) {
  impl_->reset(impl_->scene.start_q, 0.0);
}

World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::reset(const JointVectorRef& q, double time) { impl_->reset(q, time); }
void World::reset() { impl_->reset(impl_->scene.start_q, 0.0); }

void World::set_scene(const SceneConfig& scene) {
  scene.validate();
  impl_->check_start(scene.start_q);
  impl_->scene = scene;
  impl_->grasp_distance = -1.0;
}

void World::set_camera_reach(double reach) { impl_->set_camera_reach(reach); }
double World::camera_reach() const { return impl_->camera_reach; }

namespace {
void require_physical(const World& world, const char* what) {
  if (!world.physical()) {
    throw ConfigError(std::string("World::") + what +
                      ": needs WorldConfig.gripper = physical (the virtual gripper's fingers are "
                      "set with set_finger_width)");
  }
}
}  // namespace

void World::move_gripper(double width, double speed) {
  require_physical(*this, "move_gripper");
  check::finite("World::move_gripper", "width", width);
  check::non_negative("World::move_gripper", "speed", speed);
  impl_->hand->move(width, speed);
}

void World::grasp(double width, double speed, double force) {
  require_physical(*this, "grasp");
  check::finite("World::grasp", "width", width);
  check::non_negative("World::grasp", "speed", speed);
  check::non_negative("World::grasp", "force", force);
  impl_->hand->grasp(width, speed, force);
}

const GripperState& World::gripper() const {
  if (impl_->hand) return impl_->hand->state();
  impl_->virtual_gripper.width = impl_->virtual_gripper.target_width = impl_->finger_width;
  return impl_->virtual_gripper;
}

const ContactReport& World::contacts() const {
  return impl_->objects ? impl_->objects->contacts() : impl_->no_contacts;
}

bool World::physical() const { return impl_->hand != nullptr; }

void World::set_finger_width(double width) {
  check::finite("World::set_finger_width", "width", width);
  impl_->set_fingers(width);
  impl_->kin.forward(impl_->kin.positions(impl_->state), impl_->state);
  impl_->pin_off_chain_joints();
  impl_->sync_bullet();
}

void World::set_held_orientation(const Eigen::Matrix3d& base_R_camera) {
  if (!base_R_camera.allFinite() ||
      !(base_R_camera.transpose() * base_R_camera).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      base_R_camera.determinant() < 0) {
    throw ConfigError("World::set_held_orientation: expected a finite rotation matrix");
  }
  impl_->held = base_R_camera;
  impl_->grasp_distance = -1.0;
}

StepReport World::step(const Eigen::Vector3d& tool_velocity) {
  if (!tool_velocity.allFinite()) {
    std::ostringstream out;
    out << "World::step: tool_velocity = (" << tool_velocity.transpose()
        << ") m/s (tool frame): expected finite values";
    throw ConfigError(out.str());
  }
  Impl& w = *impl_;
  StepReport report;
  for (int s = 0; s < w.config.substeps_per_tick; ++s) {
    report.command = w.controller.solve(w.state, tool_velocity, &w.held, w.dt);
    w.physics_step(report.command.joint_velocities);
  }
  report.max_tracking_error = w.tracking_error();
  ++w.ticks;
  return report;
}

StepReport World::substep(const Eigen::Vector3d& linear_velocity, Frame frame) {
  if (!linear_velocity.allFinite()) {
    std::ostringstream out;
    out << "World::substep: linear_velocity = (" << linear_velocity.transpose()
        << ") m/s: expected finite values";
    throw ConfigError(out.str());
  }
  Impl& w = *impl_;
  const Eigen::Vector3d v_tool =
      frame == Frame::Tool
          ? linear_velocity
          : Eigen::Vector3d(w.state.base_T_link[w.camera_link].linear().transpose() *
                            linear_velocity);
  StepReport report;
  report.command = w.controller.solve(w.state, v_tool, &w.held, w.dt);
  w.physics_step(report.command.joint_velocities);
  report.max_tracking_error = w.tracking_error();
  return report;
}

StepReport World::step_joint_velocities(const JointVectorRef& joint_velocities) {
  Impl& w = *impl_;
  w.kin.check_positions(joint_velocities, "World::step_joint_velocities: joint_velocities");
  const JointVector wanted = joint_velocities;
  StepReport report;
  for (int s = 0; s < w.config.substeps_per_tick; ++s) {
    report.command.joint_velocities = w.bound_joint_velocities(wanted);
    w.physics_step(report.command.joint_velocities);
  }
  report.max_tracking_error = w.tracking_error();
  ++w.ticks;
  return report;
}

double World::time() const { return impl_->time; }
long World::ticks() const { return impl_->ticks; }
long World::physics_steps() const { return impl_->physics_steps; }
double World::control_period() const { return impl_->config.substeps_per_tick * impl_->dt; }
JointVector World::q() const { return impl_->kin.positions(impl_->state); }
JointVector World::qd() const { return impl_->read_qd(); }
double World::finger_width() const { return impl_->finger_width; }
const KinematicState& World::kinematic_state() const { return impl_->state; }
const Eigen::Isometry3d& World::base_T_link(int link) const {
  return impl_->kin.base_T_link(impl_->state, link);
}
const Eigen::Isometry3d& World::base_T_camera() const {
  return impl_->state.base_T_link[impl_->camera_link];
}
const Eigen::Isometry3d& World::base_T_tcp() const {
  return impl_->state.base_T_link[impl_->tcp_link];
}
const ObjectShape& World::object() const { return impl_->scene.object; }

Eigen::Isometry3d World::base_T_object() const {
  if (impl_->objects) return impl_->objects->base_T_object();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = impl_->scene.base_R_object;
  pose.translation() = impl_->scene.path.position(impl_->time);
  return pose;
}

Eigen::Isometry3d World::camera_T_object() const { return base_T_camera().inverse() * base_T_object(); }
Eigen::Vector3d World::base_p_object() const { return base_T_object().translation(); }
Eigen::Vector3d World::camera_p_object() const { return base_T_camera().inverse() * base_p_object(); }

Eigen::Vector3d World::base_v_object() const {
  return impl_->objects ? impl_->objects->object_velocity() : Eigen::Vector3d::Zero();
}

Eigen::Vector3d World::base_p_object_undisturbed() const {
  if (impl_->objects) return impl_->objects->carried_start(impl_->time);
  return impl_->scene.path.position(impl_->time);
}

double World::grasp_distance() const {
  Impl& w = *impl_;
  if (w.grasp_distance < 0) {
    // Seen along the held approach axis: the orientation the controller keeps all the way in.
    w.grasp_distance = object_grasp_distance(w.scene.object, w.held.transpose() * w.scene.base_R_object,
                                             w.config.camera.fov_deg, w.config.target);
  }
  return w.grasp_distance;
}

Eigen::Vector3d World::base_p_grasp() const {
  const Eigen::Isometry3d& c = base_T_camera();
  return c.translation() + grasp_distance() * c.linear().col(2);
}

const PinholeCamera& World::camera() const { return impl_->camera; }

ObjectSilhouette World::render_object_mask(cv::Mat& mask) const {
  return sim::render_object_mask(impl_->camera, impl_->scene.object, camera_T_object(), mask);
}

ObjectSilhouette World::project_object() const {
  return sim::project_object(impl_->camera, impl_->scene.object, camera_T_object());
}

const Kinematics& World::kinematics() const { return impl_->kin; }
const RobotDescription& World::description() const { return *impl_->description; }
const WorldConfig& World::config() const { return impl_->config; }
const SceneConfig& World::scene() const { return impl_->scene; }
int World::camera_link() const { return impl_->camera_link; }
int World::tcp_link() const { return impl_->tcp_link; }

Eigen::Isometry3d World::bullet_base_T_link(int link) const {
  Impl& w = *impl_;
  if (link < 0 || link >= static_cast<int>(w.bullet_of_link.size()) ||
      w.bullet_of_link[link] == -2) {
    throw ConfigError("World::bullet_base_T_link: link index " + std::to_string(link) +
                      " has no Bullet body");
  }
  // The cached transforms are one step stale after stepSimulation (reference notes §2.4.3).
  w.body->forwardKinematics(w.scratch_q, w.scratch_m);
  const int b = w.bullet_of_link[link];
  const btTransform body_in_world =
      b < 0 ? w.body->getBaseWorldTransform() : w.body->getLink(b).m_cachedWorldTransform;
  return to_eigen(body_in_world) * w.frames[link].in_link.inverse();
}

}  // namespace seegrasp::sim
