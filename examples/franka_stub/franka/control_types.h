// STAND-IN for libfranka's franka/control_types.h (see README.md in this folder): not libfranka.
#pragma once
#include <array>

namespace franka {

// A Cartesian velocity command for the end effector in the base frame O:
// [vx, vy, vz] in m/s, then [wx, wy, wz] in rad/s.
struct CartesianVelocities {
  CartesianVelocities(const std::array<double, 6>& cartesian_velocities) noexcept  // NOLINT
      : O_dP_EE(cartesian_velocities) {}
  std::array<double, 6> O_dP_EE{};
  bool motion_finished = false;
};

// Returning MotionFinished(command) from the callback ends the motion after this command.
inline CartesianVelocities MotionFinished(CartesianVelocities command) noexcept {
  command.motion_finished = true;
  return command;
}

}  // namespace franka
