#pragma once
// What the controller returns every tick.
#include <Eigen/Core>
#include <cstdint>

namespace seegrasp::control {

// Why the command is what it is. Every status other than Approaching ramps the velocity to zero
// (a jerk-limited ramp, never a jump).
enum class Status : std::uint8_t {
  // Following the network: velocity and width come from the policy, limited.
  Approaching,
  // The network's speed fell below stop_speed: the velocity ramps to zero and the gripper closes
  // to object_width at max_width_speed. Latched until Controller::reset().
  Converged,
  // No usable detection this tick (empty mask, disc too small or out of view): the velocity ramps
  // to zero and the gripper holds its width. Approaching resumes with the next detection.
  NoTarget,
  // Bad data this tick (non-finite network output, an image of the wrong type or size, a
  // non-finite detection, dt <= 0 or not finite, a policy that threw; in the CommandFilter also a
  // stale or non-finite command or rotation): the velocity ramps to zero, the gripper holds.
  // The next good tick recovers.
  Fault,
};

// "approaching", "converged", "no target", "fault".
const char* to_string(Status status);

struct Command {
  // m/s, in the camera frame (the eye-in-hand camera's, OpenCV's convention: x = image right,
  // y = image down, z = optical axis), the frame the model's velocity labels were recorded in.
  Eigen::Vector3d camera_linear_velocity = Eigen::Vector3d::Zero();
  // rad/s, the camera's rotation rate about its own optical axis z (right-handed: positive turns
  // x toward y, the camera clockwise as seen from behind it, so the image's content turns
  // counter-clockwise on screen). The hand turns with it, and with the hand the fingers' closing
  // direction. 0 from a policy without a yaw output (every model so far).
  double camera_yaw_rate = 0.0;
  double gripper_width = 0.0;                                 // m, 0..max_width
  Status status = Status::NoTarget;
  // Short static text saying why this status (never freed, safe to keep): "speed below
  // stop_speed", "no detection: empty mask", "non-finite network output", ...
  const char* reason = "no command yet";
  // Number of the Controller tick that produced it (1, 2, ...); 0 = no tick yet. The
  // CommandFilter tells new commands from repeated ones by it.
  std::uint64_t sequence = 0;
};

}  // namespace seegrasp::control
