#include "seegrasp/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <Eigen/Geometry>
#include <sstream>

#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/grasp_axis.hpp"
#include "seegrasp/sim/hand_view.hpp"
#include "world_impl.hpp"

namespace seegrasp::sim {

using detail::to_eigen;

std::string_view gripper_name(WorldConfig::Gripper gripper) {
  return gripper == WorldConfig::Gripper::Physical ? "physical" : "virtual";
}

WorldConfig::Gripper parse_gripper(std::string_view name, std::string_view where) {
  if (name == "physical") return WorldConfig::Gripper::Physical;
  if (name == "virtual") return WorldConfig::Gripper::Virtual;
  throw ConfigError(std::string(where) + " = \"" + std::string(name) +
                    "\": expected physical or virtual");
}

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

StepReport World::step(const Eigen::Vector3d& tool_velocity) { return step(tool_velocity, 0.0); }

StepReport World::step(const Eigen::Vector3d& tool_velocity, double yaw_rate) {
  if (!std::isfinite(yaw_rate)) {
    throw ConfigError("World::step: yaw_rate = " + std::to_string(yaw_rate) +
                      " rad/s: expected a finite number");
  }
  if (!tool_velocity.allFinite()) {
    std::ostringstream out;
    out << "World::step: tool_velocity = (" << tool_velocity.transpose()
        << ") m/s (tool frame): expected finite values";
    throw ConfigError(out.str());
  }
  Impl& w = *impl_;
  StepReport report;
  const Eigen::Vector3d w_tool(0.0, 0.0, yaw_rate);
  for (int s = 0; s < w.config.substeps_per_tick; ++s) {
    if (yaw_rate != 0.0) {
      w.held = w.held * Eigen::AngleAxisd(yaw_rate * w.dt, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      report.command = w.controller.solve(w.state, tool_velocity, &w.held, w.dt, w_tool);
    } else {
      report.command = w.controller.solve(w.state, tool_velocity, &w.held, w.dt);
    }
    w.physics_step(report.command.joint_velocities);
  }
  report.max_tracking_error = w.tracking_error();
  ++w.ticks;
  return report;
}

StepReport World::substep(const Eigen::Vector3d& linear_velocity, Frame frame, double yaw_rate) {
  if (!linear_velocity.allFinite()) {
    std::ostringstream out;
    out << "World::substep: linear_velocity = (" << linear_velocity.transpose()
        << ") m/s: expected finite values";
    throw ConfigError(out.str());
  }
  if (!std::isfinite(yaw_rate)) {
    throw ConfigError("World::substep: yaw_rate = " + std::to_string(yaw_rate) +
                      " rad/s: expected a finite number");
  }
  Impl& w = *impl_;
  Eigen::Vector3d w_tool = Eigen::Vector3d::Zero();
  if (yaw_rate != 0.0) {
    // The held orientation turns about the camera's own optical axis; the rate is fed forward.
    w.held = w.held * Eigen::AngleAxisd(yaw_rate * w.dt, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    w_tool.z() = yaw_rate;
  }
  const Eigen::Vector3d v_tool =
      frame == Frame::Tool
          ? linear_velocity
          : Eigen::Vector3d(w.state.base_T_link[w.camera_link].linear().transpose() *
                            linear_velocity);
  StepReport report;
  report.command = w.controller.solve(w.state, v_tool, &w.held, w.dt, w_tool);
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

std::vector<Eigen::Isometry3d> World::base_T_neighbours() const {
  if (impl_->objects) return impl_->objects->base_T_neighbours();
  std::vector<Eigen::Isometry3d> poses;
  for (const Neighbour& n : impl_->scene.neighbours) poses.push_back(n.base_T_neighbour);
  return poses;
}

Eigen::Isometry3d World::camera_T_object() const {
  return base_T_camera().inverse() * base_T_object();
}
Eigen::Vector3d World::base_p_object() const { return base_T_object().translation(); }
Eigen::Vector3d World::camera_p_object() const {
  return base_T_camera().inverse() * base_p_object();
}

Eigen::Vector3d World::camera_p_grasp_point() const {
  return camera_T_object() * grasp_point(object());
}

Eigen::Vector3d World::base_v_object() const {
  if (impl_->objects) return impl_->objects->object_velocity();
  // The kinematic path's velocity, by a central difference over 2 ms.
  const double t = impl_->time, h = 1e-3;
  return (impl_->scene.path.position(t + h) - impl_->scene.path.position(t - h)) / (2 * h);
}

Eigen::Vector3d World::base_p_object_undisturbed() const {
  if (impl_->objects) return impl_->objects->carried_start(impl_->time);
  return impl_->scene.path.position(impl_->time);
}

double World::grasp_distance() const {
  Impl& w = *impl_;
  if (w.grasp_distance < 0) {
    // Seen along the held approach axis: the orientation the controller keeps all the way in.
    w.grasp_distance =
        object_grasp_distance(w.scene.object, w.held.transpose() * w.scene.base_R_object,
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
  const ObjectSilhouette s =
      sim::render_object_mask(impl_->camera, impl_->scene.object, camera_T_object(), mask);
  if (impl_->config.hand_in_view) {
    occlude_mask(impl_->camera, base_T_camera(), visible_body(impl_->scene.object, base_T_object()),
                 visible_hand(), mask);
  }
  return s;
}

std::vector<VisibleBody> World::visible_hand() const {
  std::vector<int> fingers;
  for (const int link : {impl_->left_finger_link, impl_->right_finger_link}) {
    if (link >= 0) fingers.push_back(link);
  }
  return link_bodies(*impl_->description, kinematic_state(), fingers);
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
  // The cached transforms are one step stale after stepSimulation (docs/simulation.md, pitfall 3).
  w.body->forwardKinematics(w.scratch_q, w.scratch_m);
  const int b = w.bullet_of_link[link];
  const btTransform body_in_world =
      b < 0 ? w.body->getBaseWorldTransform() : w.body->getLink(b).m_cachedWorldTransform;
  return to_eigen(body_in_world) * w.frames[link].in_link.inverse();
}

}  // namespace seegrasp::sim
