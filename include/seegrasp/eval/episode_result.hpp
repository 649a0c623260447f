#pragma once
// What one closed-loop episode did: its draw, its outcome, the metrics (docs/evaluation.md) and
// the 25 Hz trace behind the figures.
//
// Frames: positions in the base frame; velocities of the command in the camera frame;
// errors in the camera frame at that tick. Units: m, m/s, m/s^2, m/s^3, s. Non-applicable values
// are NaN (written as null in JSON).
// Threading: plain values.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "seegrasp/control/command.hpp"
#include "seegrasp/eval/metrics.hpp"
#include "seegrasp/sim/object_shape.hpp"

namespace seegrasp::eval {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// m: "arrived" for the synergy statistics: beyond every controller's stopping distance (2-5 mm)
// and the success tolerance (R / 4 <= 11 mm).
inline constexpr double kSynergyNearDistance = 0.02;

// What the episode was doing at a tick: servoing, then (physical gripper) the integrator's grasp
// program.
enum class EpisodePhase : std::uint8_t { Approach, Grasp, Lift, Hold };
const char* to_string(EpisodePhase phase);

// One control tick (the frame is captured at `time`, then the command runs for one period).
struct TickRecord {
  double time = 0.0;                                       // s since the episode's start
  Eigen::Vector3d command = Eigen::Vector3d::Zero();       // m/s, camera frame: Controller output
  Eigen::Vector3d sent_mean = Eigen::Vector3d::Zero();     // m/s, base frame: mean 1 kHz output
  double width = 0.0;                                      // m, commanded gripper width
  control::Status status = control::Status::NoTarget;
  bool detected = false;                                   // the mask had the object
  Eigen::Vector3d base_p_camera = Eigen::Vector3d::Zero();  // m, the camera's origin
  Eigen::Vector3d base_p_grasp = Eigen::Vector3d::Zero();   // m, the grasp point
  Eigen::Vector3d base_p_ball = Eigen::Vector3d::Zero();    // m, the object's centre
  Eigen::Vector3d camera_error = Eigen::Vector3d::Zero();   // m, object centre - grasp point
  EpisodePhase phase = EpisodePhase::Approach;
  double finger_width = 0.0;  // m, the fingers' actual opening
  double grasp_force = 0.0;   // N, the smaller pad force (physical gripper)
};

// How an episode ended.
enum class Outcome : std::uint8_t {
  // Physical gripper (grasp_program.hpp).
  Lifted,              // held by both pads at lifted_height at the end of the hold: success
  Knocked,             // pushed more than knock_distance before the grasp closed, not lifted
  Slipped,             // held when the fingers stopped, dropped during the lift or hold
  Missed,              // the fingers closed on air (not both pads on the object)
  // Virtual gripper (success_criteria.hpp).
  Grasped,             // the success rule held at convergence
  GraspedTracking,     // dynamic scenario: it held while following the object, not converged
  ConvergedOffTarget,  // converged and closed with the object outside the tolerance
  // Both.
  TableCollision,      // "fingers in table": pressed on a support (physical), or the virtual
                       // fingertips were in the table at the grasp
  CollisionReflex,     // physical: the hand pushed the object harder than the program's
                       // collision_reflex_force before the grasp, and the arm stopped
  LostTarget,          // no detection for SuccessCriteria::lost_target_s
  Timeout,             // max_time_s ran out (precision mode: no standstill in time)
  Standstill,          // precision mode: the arm came to rest; success says where
  StartFailed,         // the start pose could not be reached (IK); not run
};
const char* to_string(Outcome outcome);

struct EpisodeResult {
  std::uint64_t index = 0;
  // ---- the draw ----
  sim::ObjectShape::Kind object = sim::ObjectShape::Kind::Sphere;
  double ball_radius = 0.0;       // m, the size (a sphere's radius; others: equivalent radius)
  double object_width = 0.0;      // m, w_s: across the fingers at the goal
  double mass = kNaN;             // kg (physical)
  double friction = kNaN;         // the object's friction coefficient (physical)
  double grasp_distance = 0.0;    // m, camera to ball centre at the grasp (the stopping distance)
  int ring = 0;
  double start_distance = 0.0;    // m, |camera - its grasp pose| at the start
  double object_size = 0.0;       // m, the size drawn (a sphere's radius; DemoStart::size)
  int size_class = -1;            // with a bracket: the object's size class; -1 without
  // The size bin the object falls in: [ball_radius_min, ball_radius_max] in 2 x size_classes
  // equal bins (each class's smaller and larger half), m.
  int size_bin = 0;
  double size_bin_min = 0.0, size_bin_max = 0.0;
  Eigen::Vector3d base_p_ball_start = Eigen::Vector3d::Zero();  // m, the ball at the start
  double tilt_azimuth_deg = kNaN;  // deg, the table's lean direction (tilt > 0)

  // ---- outcome ----
  bool success = false;
  Outcome outcome = Outcome::Timeout;
  double duration_s = 0.0;           // s simulated
  double time_to_converge_s = kNaN;  // s, first Converged status
  double time_to_grasp_s = kNaN;     // s, first tick of the held grasp (success only)
  double final_error = kNaN;         // m, |ball centre - grasp point| at the end
  Eigen::Vector3d camera_final_error = Eigen::Vector3d::Constant(kNaN);  // m, camera axes
  double final_width = kNaN;         // m, commanded at the end
  double table_clearance = kNaN;     // m, fingertips above the table at the grasp (table only)
  bool standstill = false;           // precision mode: the arm came to rest
  // ---- the physical grasp ----
  double time_to_lift_s = kNaN;      // s, the object's centre first lifted_height above rest
  double displacement_before_grasp = kNaN;  // m, the largest push before the grasp closed
  bool knocked = false;              // that push exceeded knock_distance (lifted or not)
  // N, the largest contact force before the grasp was triggered: a pad or the hand on the object,
  // the hand on a support or a neighbour (GraspJudge::peak_contact_force_before_grasp).
  double peak_contact_force_before_grasp = kNaN;
  double grasp_force = kNaN;         // N, the smaller pad force at the end of the hold
  // ---- clutter (the clutter scenario's neighbours; 0 / NaN / false elsewhere) ----
  int neighbours = 0;                      // placed around the object
  double neighbour_displacement = kNaN;    // m, the farthest any of them ended from its start
  bool neighbour_disturbed = false;        // that exceeded ClutterConfig::disturbed_distance
  double lift_height = kNaN;         // m, the object's rise at the end

  // ---- the paper's metrics at the policy's last evaluation (convergence or standstill) ----
  double gamma = kNaN;   // m/s, Eq. 5 on the policy's de-normalised output
  double ew = kNaN;      // Eq. 6, normalised, signed (Table 1)
  // rad/s: the yaw rate the network still commands there (beside gamma and e_w), for a model
  // with a yaw output; NaN otherwise.
  double yaw_rate = kNaN;
  // ---- synergy (Eq. 7) ----
  double synergy_rank_correlation = kNaN;  // Spearman(s, distance): < 0 = grows as d shrinks
  // Largest s while farther than kSynergyNearDistance from the grasp pose (before arrival: the
  // sequential baseline's is 0 there), and the mean s closer than that.
  double synergy_max_far = kNaN;
  double synergy_mean_near = kNaN;
  // ---- motion ----
  double path_length = 0.0;          // m, camera path
  double peak_accel_command = 0.0;   // m/s^2, of the 1 kHz base-frame output
  double peak_jerk_command = 0.0;    // m/s^3, of the 1 kHz base-frame output
  double peak_speed_command = 0.0;   // m/s, of the 1 kHz base-frame output
  double peak_accel_arm = 0.0;       // m/s^2, of the simulated camera, from 25 Hz positions
  double peak_jerk_arm = 0.0;        // m/s^3, of the simulated camera, from 25 Hz positions

  std::vector<TickRecord> ticks;       // the 25 Hz trace (kept when asked: EpisodeOptions)
  std::vector<SynergySample> synergy;  // the synergy curve (always kept: a few kB)
};

}  // namespace seegrasp::eval
