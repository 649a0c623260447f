#pragma once
// The limits and settings of the controller, shared by the 25 Hz Controller, the 1 kHz
// CommandFilter and the AsyncController.
//
// Units: SI throughout (m, m/s, m/s^2, m/s^3, s); every duration's name ends in _s, angles in
// _deg. Velocities and accelerations are those of the camera frame's origin; the limits are on the Euclidean norm of the 3-vector (whole-vector
// saturation keeps the direction), so they hold in any frame.
//
// Why these defaults. The Franka Panda's Cartesian translation limits are 1.7 m/s, 13 m/s^2 and
// 6500 m/s^3; they are what the robot refuses, not what a servo should use next to a person, and
// the 6500 m/s^3 jerk bound only guards 1 ms discontinuities. We stay well inside them:
//   max_speed 0.25 m/s   ISO 10218-1's "reduced speed" for collaborative work; ~15% of 1.7.
//                        The scripted expert is faster far from the object (up to ~0.4 m/s),
//                        so far away the learned field is saturated; near the object, where
//                        precision matters, it is not (the paper's last centimetres run at a
//                        few cm/s).
//   max_accel 2 m/s^2    ~15% of 13; stops from max_speed in ~0.15 s and ~2 cm.
//   max_jerk 50 m/s^3    <1% of 6500; reaches max_accel in 0.04 s, one 25 Hz period, so the
//                        1 kHz stage can smooth every 25 Hz step within one period.
//   stop_speed 0.025 m/s paper §5.5: 1 mm per 25 Hz period.
//   max_width unset      taken from the model (the gripper opening its width output was trained
//                        for, nn/model_setup.hpp); a value given here must agree with it.
//                        The Franka Hand opens 0.08 m; max_width_speed 0.1 m/s is its usual speed.
//   stale_after_s 0.2 s  five 25 Hz periods: a camera frame or two may be late, not five.
//   object_width 0.05 m  the 50 mm reference ball; set it for each object (docs/integration.md).
// The yaw rate (the camera's rotation about its optical axis) has its own limits, against the
// Panda's Cartesian rotation limits of 2.5 rad/s, 25 rad/s^2 and 12500 rad/s^3:
//   max_yaw_rate 0.8 rad/s    ~30% of 2.5: a box's worst case, a quarter turn (its symmetry
//                             wraps anything more), takes ~2 s, inside an approach of ~3 s; a
//                             fingertip 40 mm off the axis then moves at 3 cm/s.
//   max_yaw_accel 4 rad/s^2   16% of 25: full rate in 0.2 s.
//   max_yaw_jerk 100 rad/s^3  <1% of 12500: max_yaw_accel in 0.04 s, one 25 Hz period, as for
//                             the translation.
#include <optional>
#include <string>

#include "seegrasp/nn/head_precision.hpp"

namespace seegrasp::control {

struct ControllerConfig {
  double max_speed = 0.25;  // m/s, > 0: whole-vector saturation (direction kept)
  double max_accel = 2.0;   // m/s^2, > 0: on the norm of the acceleration vector
  double max_jerk = 50.0;   // m/s^3, > 0: on the norm of the jerk vector
  double max_yaw_rate = 0.8;    // rad/s, > 0: the yaw rate's magnitude
  double max_yaw_accel = 4.0;   // rad/s^2, > 0
  double max_yaw_jerk = 100.0;  // rad/s^3, > 0
  // rad/s, >= 0 and < max_yaw_rate: convergence also waits for the policy's yaw rate to be at
  // most this (0.05: 2 mrad per tick), so the hand does not close while still turning. A policy
  // without a yaw output (rate 0) always meets it.
  double stop_yaw_rate = 0.05;
  // m/s, >= 0 and < max_speed: a network speed below this latches Converged (paper §5.5,
  // 0.025 = 1 mm per 25 Hz tick). 0 disables convergence (run to standstill, the paper's
  // precision protocol).
  double stop_speed = 0.025;
  double object_width = 0.05;  // m, w_s in [0, max_width]: what the gripper closes to
  // m, > 0 if set: the opening the width output's n = 1 stands for. Unset (the default): the
  // model's recorded gripper_max_width (Controller::load); a value given must equal it, or the
  // controller is refused naming both. Required for a policy that records no setup. After
  // construction Controller::config() always holds it, and the CommandFilter takes it from there.
  std::optional<double> max_width{};
  double max_width_speed = 0.1;  // m/s, > 0: rate limit of the commanded width
  // s, 0 (disabled) or > period_s: a command older than this ramps to zero in the CommandFilter
  // and the AsyncController; they resume when a new command arrives.
  double stale_after_s = 0.2;
  // s, > 0: the nominal control period (25 Hz). The CommandFilter interpolates over it; a tick
  // whose dt is unusable (<= 0, NaN, inf) integrates its ramp to zero with it instead.
  double period_s = 0.04;
  // deg, in (0, 180) if set: the FOV across your camera's square crop. Read only for a model
  // trained with per-camera targets (nn::ModelSetup::per_camera_target): it picks the target disc
  // the network drives toward (vision::target_for_camera); unset = the middle of the model's FOV
  // range. Without knowing the FOV, take a target observation at the grasp pose and pass it to
  // Controller::set_target instead. A fixed-target model ignores it.
  std::optional<double> camera_fov_deg{};
  // OpenMP threads for the network's forward pass, in [0, 256]; 0 = one per core, as everywhere
  // in the library. The default 1 leaves the other cores to the robot's real-time loop.
  int inference_threads = 1;
  // How the inference session stores the network head's weights: F32 (the model's own), Bf16
  // (half the memory traffic of the memory-bound head) or Int8 (a quarter), at an accuracy cost
  // measured on a trained model in docs/network.md (nn/head_precision.hpp).
  nn::HeadPrecision head_precision = nn::HeadPrecision::F32;

  // Throws ConfigError (a seegrasp::Error) naming the field, its value and the allowed
  // range: "ControllerConfig.max_speed = nan: expected a finite number > 0". Catches the classic
  // mistake of a NaN limit that silently disables a clamp.
  void validate() const;

  // One line "max_speed=0.25 max_accel=2 ... max_width=model" for logs and saved run settings.
  std::string to_string() const;
};

}  // namespace seegrasp::control
