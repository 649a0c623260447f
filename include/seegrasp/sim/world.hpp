#pragma once
// The simulated world: the robot as a Bullet btMultiBody (double precision) driven by joint
// velocity motors, the object, and the eye-in-hand camera.
//
// Time: physics runs at physics_rate_hz (250 Hz); one control tick (step) is exactly
// substeps_per_tick physics steps (10, so 25 Hz as in the paper). The Cartesian controller is
// re-solved at every physics step with the tick's commanded tool velocity held, as a robot's own
// Cartesian-velocity interface does, so the camera moves in a straight line within a tick.
//
// Frames: base frame = the URDF root link (z up); tool frame = camera frame (see camera.hpp).
// Units: m, rad, s, m/s, rad/s, N.
//
// Two gripper models (WorldConfig::gripper):
//   Virtual   the paper's (§4.2.1): the fingers are set kinematically (set_finger_width), the
//             object follows its path, nothing touches anything; every collider is in the world
//             only to make Bullet solve the motors.
//   Physical  the Franka Hand: the two finger joints are motor-driven (move_gripper, grasp:
//             force-limited, franka_hand.hpp); the object is a dynamic rigid body on its support
//             (table, pedestal, moving plate), under gravity, and so are the scene's neighbours
//             (clutter, on the table); the hand's and fingers' colliders touch the object, the
//             neighbours and the supports, with the contact parameters of ContactConfig;
//             contacts() reports the pad forces of each physics step.
// Both: rigid-body dynamics of the arm under gravity (compensated by joint torques, as a real
// Franka does), velocity motors with the URDF effort limits, joint-limit constraints (in the
// solver while a joint is within 0.15 rad of a limit).
//
// The camera mount (set_camera_reach): the camera sits on the hand's approach axis, `reach`
// behind the TCP (the pads' centre). The image-based controller stops where the object's image
// equals the target, i.e. with the object grasp_distance() ahead of the camera; an integrator
// sets the mount to that distance per object, as the paper's adjustable gripper is set, so the
// object ends between the pads.
//
// Determinism: the same description, configs and calls give bit-identical states.
// Threading: a World is not thread-safe; separate Worlds may run on separate threads.
// Bullet types never appear here.
#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/color_camera.hpp"
#include "seegrasp/sim/grasp_state.hpp"
#include "seegrasp/sim/kinematics.hpp"
#include "seegrasp/sim/object_renderer.hpp"
#include "seegrasp/sim/physics_config.hpp"
#include "seegrasp/sim/robot_description.hpp"
#include "seegrasp/sim/scene.hpp"
#include "seegrasp/sim/velocity_controller.hpp"

namespace seegrasp::sim {

struct WorldConfig {
  std::string camera_link = "panda_camera";          // camera frame = controlled tool frame
  std::string tcp_link = "panda_hand_tcp";           // reported as the TCP (dataset states)
  std::string finger_joint = "panda_finger_joint1";  // "" if the robot has no fingers
  double physics_rate_hz = 250.0;                    // Hz, in [50, 10000]
  int substeps_per_tick = 10;                        // physics steps per control tick, in [1, 100]
  int solver_iterations = 30;  // Bullet solver iterations, in [1, 1000]; 20-30 track tightly
  double gravity = 9.81;       // m/s^2 along base -z, >= 0
  // Joint torques cancelling gravity are applied at every physics step (a real Franka's
  // controller does this), so the velocity motors only fight inertia.
  bool gravity_compensation = true;
  CameraConfig camera{};
  VelocityControllerConfig controller{};
  vision::TargetImageConfig target{};  // sets the stopping distance (grasp_distance)
  enum class Gripper { Virtual, Physical };
  Gripper gripper = Gripper::Virtual;
  HandConfig hand{};        // physical gripper only
  ContactConfig contact{};  // physical gripper only
  // The fingers in the camera's view (hand_view.hpp): render_object_mask loses what they hide
  // of the object, and visible_hand() gives them to the colour camera. Either gripper.
  bool hand_in_view = false;
  // Throws ConfigError naming the field.
  void validate() const;
};

// "virtual" | "physical", as on the command line and in reports.
std::string_view gripper_name(WorldConfig::Gripper gripper);
// Throws ConfigError naming `where` (e.g. "--gripper") and the names allowed.
WorldConfig::Gripper parse_gripper(std::string_view name, std::string_view where);

// What one tick did.
struct StepReport {
  VelocityCommand command;        // the controller's output at the last physics step
  double max_tracking_error = 0;  // rad/s, max |qd - qd_commanded| at the end of the tick
};

class World {
 public:
  // Builds the Bullet world and resets to scene.start_q at time 0. Throws ConfigError for bad
  // configs, unknown link/joint names or a start_q of the wrong size.
  World(const RobotDescription& robot, const WorldConfig& config = {},
        const SceneConfig& scene = {});
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Joints at q (clamped into the limits), at rest; time set to `time`; the held camera
  // orientation becomes the one at q. Throws ConfigError for a wrong size or non-finite q.
  void reset(const JointVectorRef& q, double time = 0.0);
  void reset();  // to scene().start_q at time 0
  // Replaces the scene (object, path, table, support); keeps the robot's state; the object takes
  // its place at the next reset(). Throws ConfigError.
  void set_scene(const SceneConfig& scene);
  // Virtual gripper: opens the fingers to `width` (m, clamped to [0, 2 * finger upper limit]),
  // set kinematically. Physical gripper: puts the fingers at `width` at rest (a start state, not
  // a motion: use move_gripper while running). No-op without fingers. Throws ConfigError if not
  // finite.
  void set_finger_width(double width);
  // The orientation the Cartesian controller holds for the camera. Set by reset().
  void set_held_orientation(const Eigen::Matrix3d& base_R_camera);
  // Mounts the camera `reach` m (> 0) behind the TCP on the hand's approach axis (see the file
  // comment); the joint positions are kept, so the camera moves. Throws ConfigError for a robot
  // whose camera and TCP are not fixed to the same link, or a bad reach.
  void set_camera_reach(double reach);
  double camera_reach() const;  // m, the current distance from the camera to the TCP

  // Physical gripper (throw ConfigError with the virtual one, or for non-finite arguments):
  // move(width, speed): the fingers servo to `width` (m) at up to `speed` (m/s of width);
  // grasp(width, speed, force): they close at `speed` until they stop, then each presses with
  // `force` (N, up to HandConfig::max_force) for as long as the grasp lasts. The commands take
  // effect from the next physics step.
  void move_gripper(double width, double speed);
  void grasp(double width, double speed, double force);
  // The hand's state after the last physics step (virtual gripper: Idle at finger_width()).
  const GripperState& gripper() const;
  // The contacts of the last physics step (virtual gripper: all zero).
  const ContactReport& contacts() const;
  bool physical() const;

  // One control tick with a commanded tool-frame linear velocity (m/s) and zero angular
  // velocity. Throws ConfigError for a non-finite velocity (nothing is stepped then).
  StepReport step(const Eigen::Vector3d& tool_velocity);
  // The same with a yaw rate (rad/s) about the camera's optical axis, fed forward as substep()
  // does it; yaw_rate 0 is step(tool_velocity) exactly. Throws ConfigError for a non-finite one.
  StepReport step(const Eigen::Vector3d& tool_velocity, double yaw_rate);
  // One control tick with joint velocity targets (rad/s, DOF order), clamped to the velocity
  // limits and braked before the position limits. Throws ConfigError for a wrong size/non-finite.
  StepReport step_joint_velocities(const JointVectorRef& joint_velocities);

  // One physics step (1 / physics_rate_hz s) with a commanded linear velocity of the camera frame
  // (m/s) expressed in `frame`, and a yaw rate (rad/s) about the camera's optical axis: the held
  // orientation (set_held_orientation) turns by yaw_rate / physics_rate_hz about its own z, and
  // the arm follows it. For drivers faster than the control tick, e.g. a 1 kHz command filter
  // that outputs base-frame velocities: substeps_per_tick calls with the tool-frame velocity v and
  // no yaw are bit-identical to step(v). Does not count as a tick.
  // Throws ConfigError for a non-finite velocity or yaw rate.
  enum class Frame { Tool, Base };
  StepReport substep(const Eigen::Vector3d& linear_velocity, Frame frame = Frame::Tool,
                     double yaw_rate = 0.0);

  // ---- State (after the last reset/step) ----
  double time() const;                                 // s
  long ticks() const;                                  // step() calls since reset
  long physics_steps() const;                          // physics steps since reset
  double control_period() const;                       // s, substeps_per_tick / physics_rate_hz
  JointVector q() const;                               // rad
  JointVector qd() const;                              // rad/s
  double finger_width() const;                         // m
  const KinematicState& kinematic_state() const;       // forward kinematics at q()
  const Eigen::Isometry3d& base_T_link(int link) const;  // a URDF link frame
  const Eigen::Isometry3d& base_T_camera() const;        // the camera (= tool) frame
  const Eigen::Isometry3d& base_T_tcp() const;           // the TCP between the fingertips
  // The object: its pose at time() (virtual: the path's point, base_R_object; physical: the
  // rigid body's), base frame and camera frame.
  const ObjectShape& object() const;
  Eigen::Isometry3d base_T_object() const;
  Eigen::Isometry3d camera_T_object() const;
  Eigen::Vector3d base_p_object() const;    // m, the object's centre
  Eigen::Vector3d camera_p_object() const;  // m, the same in the camera frame
  // m, camera frame: where the fingers are to close (sim::grasp_point; the centre but for a tall
  // can or box). The goal is grasp_distance() behind it along the optical axis.
  Eigen::Vector3d camera_p_grasp_point() const;
  Eigen::Vector3d base_v_object() const;    // m/s, the centre's velocity (virtual: the path's)
  // The scene's neighbours now, in SceneConfig::neighbours' order (virtual: where they were put).
  std::vector<Eigen::Isometry3d> base_T_neighbours() const;
  // Where the object's centre would be had nothing touched it (a fixed support: its start; a
  // plate: carried along). The object's displacement is base_p_object() - this.
  Eigen::Vector3d base_p_object_undisturbed() const;
  // The stopping distance D: camera to object centre when the object, seen along the held
  // approach axis, makes the target image (object_grasp_distance; for a sphere
  // grasp_distance(R, FOV, target)). base_p_grasp() = camera origin + D * optical axis: where the
  // object's grasp point (camera_p_grasp_point) is at the goal; with set_camera_reach(D) it is
  // the TCP.
  double grasp_distance() const;
  Eigen::Vector3d base_p_grasp() const;

  // ---- Camera ----
  const PinholeCamera& camera() const;
  // Renders the object's exact silhouette as the camera sees it now into `mask` (resolution^2
  // CV_8UC1; allocation-free once sized), less what the fingers hide with hand_in_view, and
  // returns the whole object's analytic projection.
  ObjectSilhouette render_object_mask(cv::Mat& mask) const;
  // The fingers' boxes (body and pad of each) at the current opening, base frame, as the colour
  // camera draws them (hand_view.hpp); empty for a robot without fingers.
  std::vector<VisibleBody> visible_hand() const;
  ObjectSilhouette project_object() const;

  // ---- Models ----
  const Kinematics& kinematics() const;
  const RobotDescription& description() const;
  const WorldConfig& config() const;
  const SceneConfig& scene() const;
  int camera_link() const;
  int tcp_link() const;

  // Bullet's own pose of a URDF link frame (base frame), refreshed for the current state; for
  // tests that check Bullet against our kinematics. Throws ConfigError for a link that has no
  // Bullet body (massless leaves such as the TCP): use base_T_link for those.
  Eigen::Isometry3d bullet_base_T_link(int link) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::sim
