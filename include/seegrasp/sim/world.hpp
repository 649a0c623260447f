#pragma once
// The simulated world: the robot as a Bullet btMultiBody (double precision) driven by joint
// velocity motors, the kinematic ball, and the eye-in-hand camera.
//
// Time: physics runs at physics_rate_hz (250 Hz); one control tick (step) is exactly
// substeps_per_tick physics steps (10, so 25 Hz as in the paper). The Cartesian controller is
// re-solved at every physics step with the tick's commanded tool velocity held, as a robot's own
// Cartesian-velocity interface does, so the camera moves in a straight line within a tick.
//
// Frames: base frame = the URDF root link (z up); tool frame = camera frame (see camera.hpp).
// Units: m, rad, s, m/s, rad/s.
//
// What is simulated: rigid-body dynamics of the arm under gravity (compensated by joint torques,
// as a real Franka does), velocity motors with the URDF effort limits, joint-limit constraints
// (in the solver while a joint is within 0.15 rad of a limit). Not simulated: contacts (every
// collider is in the world only to make Bullet solve the motors; it collides with nothing), the
// gripper's action (the fingers are set kinematically by set_finger_width), the ball's dynamics.
//
// Determinism: the same description, configs and calls give bit-identical states.
// Threading: a World is not thread-safe; separate Worlds may run on separate threads.
// Bullet types never appear here.
#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/kinematics.hpp"
#include "seegrasp/sim/robot_description.hpp"
#include "seegrasp/sim/scene.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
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
  vision::TargetImageConfig target{};  // sets the virtual gripper's reach (grasp_distance)
  // Throws ConfigError naming the field.
  void validate() const;
};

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
  // Replaces the scene (ball, radius, table); keeps the robot's state. Throws ConfigError.
  void set_scene(const SceneConfig& scene);
  // Opens the virtual gripper to `width` (m, clamped to [0, 2 * finger upper limit]): the finger
  // joints are set kinematically. No-op without fingers. Throws ConfigError if not finite.
  void set_finger_width(double width);
  // The orientation the Cartesian controller holds for the camera. Set by reset().
  void set_held_orientation(const Eigen::Matrix3d& base_R_camera);

  // One control tick with a commanded tool-frame linear velocity (m/s) and zero angular
  // velocity. Throws ConfigError for a non-finite velocity (nothing is stepped then).
  StepReport step(const Eigen::Vector3d& tool_velocity);
  // One control tick with joint velocity targets (rad/s, DOF order), clamped to the velocity
  // limits and braked before the position limits. Throws ConfigError for a wrong size/non-finite.
  StepReport step_joint_velocities(const JointVectorRef& joint_velocities);

  // One physics step (1 / physics_rate_hz s) with a commanded linear velocity of the camera frame
  // (m/s) expressed in `frame`, and zero angular velocity. For drivers faster than the control
  // tick, e.g. a 1 kHz command filter that outputs base-frame velocities: substeps_per_tick calls
  // with the tool-frame velocity v are bit-identical to step(v). Does not count as a tick.
  // Throws ConfigError for a non-finite velocity.
  enum class Frame { Tool, Base };
  StepReport substep(const Eigen::Vector3d& linear_velocity, Frame frame = Frame::Tool);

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
  Eigen::Vector3d base_p_ball() const;                   // m, the ball's centre at time()
  Eigen::Vector3d camera_p_ball() const;                 // m, the same in the camera frame
  double ball_radius() const;                          // m
  // The virtual gripper: reach D = grasp_distance(ball radius, FOV, target); base_p_grasp() is
  // the grasp point, camera origin + D * optical axis, in the base frame.
  double grasp_distance() const;
  Eigen::Vector3d base_p_grasp() const;

  // ---- Camera ----
  const PinholeCamera& camera() const;
  // Renders what the camera sees now into `mask` (resolution^2 CV_8UC1; allocation-free once
  // sized) and returns the analytic projection of the ball.
  SphereProjection render_ball_mask(cv::Mat& mask) const;
  SphereProjection project_ball() const;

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
