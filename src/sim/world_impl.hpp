#pragma once
// World's private state (world.cpp: the public API and the stepping; world_impl.cpp: building the
// Bullet multibody, the colliders, the hand and the camera mount). Private to seegrasp::sim.
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <memory>
#include <sstream>
#include <utility>
#include <vector>

#include "franka_hand.hpp"
#include "physical_scene.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/world.hpp"

namespace seegrasp::sim {

namespace detail {

btVector3 bt(const Eigen::Vector3d& v);
btQuaternion bt(const Eigen::Matrix3d& r);
Eigen::Isometry3d to_eigen(const btTransform& t);
btTransform to_bt(const Eigen::Isometry3d& t);

// Bullet wants a diagonal inertia in the body frame: the body frame of a link is its COM with
// the tensor's principal axes (what Bullet's own URDF importer does), as a proper rotation.
struct BodyFrame {
  Eigen::Isometry3d in_link = Eigen::Isometry3d::Identity();  // body frame in the URDF link frame
  Eigen::Vector3d principal_inertia = Eigen::Vector3d::Zero();
  double mass = 0.0;
};

BodyFrame body_frame_of(const Link& link, bool movable);

// The URDF links' nearest ancestors that have a Bullet body, and each link's URDF frame in that
// ancestor's URDF frame (by URDF link); `count` bodies besides the base.
struct BodyTree {
  std::vector<int> body_parent;
  std::vector<Eigen::Isometry3d> from_body;
  int count = 0;
};

}  // namespace detail

using detail::BodyFrame;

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
  double dt = 0.004;  // s, one physics step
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

  ~Impl();

  void check_start(const Eigen::VectorXd& q) const {
    if (q.size() != kin.dof()) {
      std::ostringstream out;
      out << "SceneConfig.start_q has " << q.size() << " entries, expected " << kin.dof()
          << " for robot '" << description->name() << "'";
      throw ConfigError(out.str());
    }
  }

  void build_bullet();
  // build_bullet's steps, in this order.
  detail::BodyTree choose_bodies();  // fills bullet_of_link and frames
  void make_multibody(const detail::BodyTree& tree);
  void setup_link(std::size_t link, const detail::BodyTree& tree);
  void make_dynamics_world();
  void add_motors_and_limits();
  void find_pinned_joints(int bodies);

  // The fingers (the leader finger joint's child and its mimic's) and the hand they hang on.
  void find_hand();

  // The fixed joints carrying the camera and the TCP, which must hang on the same link.
  std::pair<int, int> mount_joints() const;

  double initial_camera_reach() const;

  void set_camera_reach(double reach);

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

  void add_collider(int link, int bullet_index);

  // After any direct change of joint positions: refresh the link transforms and move the
  // colliders with them (docs/simulation.md, pitfall 2).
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
      p.neighbours = scene.neighbours;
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
    world->stepSimulation(dt, 0, dt);  // exactly one step of dt (docs/simulation.md, pitfall 6)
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

}  // namespace seegrasp::sim
