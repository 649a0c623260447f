#pragma once
// The scripted expert of paper §4.2.2 — Eq. 2 (position quadratic in time, arriving at rest) and
// Eq. 3 (gripper width linear in time) — written as a field over the relative pose, so that the
// label of an image depends on what the camera sees and on nothing else.
//
// Why a field: the policy sees only the two images. Eq. 2 with a fixed duration gives two
// different velocities at the same relative pose (a demonstration that started far away moves
// faster than one that started close). A quadratic that arrives at rest with a fixed deceleration
// a, p(t) = p* + (p0 - p*)(1 - t/T)^2 with T = sqrt(2 |p0 - p*| / a), moves in a straight line
// with speed sqrt(2 a d) at distance d, whatever the start. Its time-to-go sqrt(2 d / a) is then
// a function of d too, so a width that is linear in time-to-go is linear in time (Eq. 3).
//
// Two changes make the field usable in a 25 Hz closed loop, both documented in docs/expert.md:
//   - the last millimetres use a proportional tail v = k d (k = final_gain); the pure square
//     root has an infinite slope at d = 0 and would make a sampled loop chatter around the goal;
//   - the gripper finishes closing a little before the goal (close_end_distance, outside the
//     tail), and stays closed inside it, so the width at the goal does not depend on the last
//     millimetres of error and the width label's slope stays bounded.
//
// Scale: a ball of radius 2R at twice the distance makes the same image as a ball of radius R,
// so the field is expressed in distance x reference_radius / R. Labels agree on such pairs. In
// physical terms a ball of radius R is approached with deceleration a x reference_radius / R and
// the gripper closes over close_time x R / reference_radius.
//
// All vectors are in the camera (tool) frame, in metres and m/s.
#include <Eigen/Core>

namespace seegrasp::expert {

struct ExpertFieldConfig {
  // The defaults keep three things at once (docs/expert.md):
  //   - labels change slowly with the pose (the label invariant: poses 1 mm apart, labels within 2% of the
  //     range): the velocity's slope is at most k (1.6% per mm of a 1 m/s range with k = 16);
  //     the width's slope peaks where closing ends, 1 / (close_time * sqrt(2 a d_end)), 1.7% per
  //     mm with a = 0.4, close_time = 0.6 and d_end = close_end_distance = 12 mm;
  //   - the loop stops close to the goal: the controller stops below 1 mm per tick (0.025 m/s),
  //     which the tail reaches at 0.025 / k = 1.6 mm (reference radius); a gentler tail (k = 8)
  //     would stop 3 mm short;
  //   - demonstrations mostly start open: closing starts at a (T_end + close_time)^2 / 2 =
  //     0.14 m from the goal (reference radius), T_end = sqrt(2 d_end / a).
  // The gripper is closed to the object's width for the last d_end: 12 mm above the equator of a
  // 2.5 cm ball its chord is 44 mm, so the closed fingers (50 mm apart) still clear it.
  double reference_radius = 0.025;  // m: the ball radius for which the numbers below hold
  double deceleration = 0.4;        // m/s^2: a in Eq. 2
  double final_gain = 16.0;         // 1/s: k of the proportional tail, < 2 / control period
  double max_speed = 0.5;           // m/s: cap on the speed far from the goal
  double close_time = 0.6;          // s: the gripper closes over this much time-to-go
  double close_end_distance = 0.012;  // m (reference radius): closing ends here, >= tail_distance
  // The funnel, in [0, 2); 0 (the default) is the straight line. With c > 0 the field aims at the
  // point c |lateral error| short of the goal along the optical axis. The lateral error then
  // shrinks faster than the distance along the axis, and the last part of the approach runs along
  // it: the fingers come down around the object instead of sweeping into its side from an
  // oblique start. With the straight line the expert pushed 8% of the balls more than 1 cm
  // before its grasp closed; with c = 0.5, 0.5%. Below that cone the field backs off along the
  // axis. The speed along the bent path is raised so that the distance to the goal still falls
  // as Eq. 2 says and the width closes linearly in time (Eq. 3). Opt-in for now:
  // docs/expert.md says why it is not the default.
  double funnel_slope = 0.0;

  // Throws ConfigError naming the field.
  void validate() const;

  // Distance (at the reference radius) below which the proportional tail applies, m.
  double tail_distance() const { return 2.0 * deceleration / (final_gain * final_gain); }
  // Distance (at the reference radius) where the gripper has finished closing, m: the larger of
  // close_end_distance and tail_distance(), so closing always happens in the quadratic phase and
  // stays linear in time (Eq. 3).
  double closed_distance() const;
};

struct ExpertCommand {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s, camera frame
  double width_fraction = 1.0;  // 1 = fully open (w_max), 0 = closed to the object (w_s)
};

// A full-width top the fingertips must come down past centred on it (an upright can or box;
// expert/top_clearance.hpp computes it). While the lateral error |(x, y)| of camera_p_goal is
// beyond `slack` the motion heads for the goal raised by `height` along the optical axis
// (smoothly, from slack / 2 to slack), i.e. to a point with the fingertips above the top; there
// the field's own tail centres the hand, and the raised goal comes down as the lateral error
// falls. The width still closes by the distance to the goal itself. The default (height 0) is no
// top: the field as it was.
struct TopPass {
  double height = 0.0;  // m, >= 0: the aim's rise, along the optical axis
  double slack = 0.0;   // m, > 0 with a height: the lateral error the open hand tolerates
};

// The expert's command for a camera that must move to `camera_p_goal` (m, in the camera frame:
// where the camera sits at the grasp pose, the "goal") to grasp a ball of `radius` m, past
// `top` if there is one. Pure and deterministic. Throws ConfigError on a non-finite displacement,
// radius <= 0 or a top with height > 0 and slack <= 0.
ExpertCommand expert_command(const ExpertFieldConfig& config, const Eigen::Vector3d& camera_p_goal,
                             double radius, const TopPass& top = {});

// Speed of the field at scaled distance `d_ref` (m at the reference radius), m/s.
double expert_speed(const ExpertFieldConfig& config, double d_ref);

// Time-to-go of the quadratic phase at scaled distance `d_ref`, s: sqrt(2 d / a).
double quadratic_time_to_go(const ExpertFieldConfig& config, double d_ref);

// The gripper's width fraction at scaled distance `d_ref`.
double expert_width_fraction(const ExpertFieldConfig& config, double d_ref);

// The paper-literal expert (kept for comparison): Eq. 2 with a fixed duration T from the start,
// and Eq. 3 over the whole duration. It violates "same image, same label": two demonstrations
// passing the same pose at different times get different velocities. Stateful, by design.
class PaperLiteralExpert {
 public:
  // `start_p_goal`: the goal in the camera frame at t = 0 ("start"), m; `duration`: T in s (> 0).
  PaperLiteralExpert(const Eigen::Vector3d& start_p_goal, double duration);
  // Velocity and width at time t (s since the start); zero velocity, closed gripper after T.
  ExpertCommand command(double t) const;
  double duration() const { return duration_; }

 private:
  Eigen::Vector3d start_p_goal_;
  double duration_;
};

}  // namespace seegrasp::expert
