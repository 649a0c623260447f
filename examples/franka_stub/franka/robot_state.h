// STAND-IN for libfranka's franka/robot_state.h (see README.md in this folder): not libfranka.
#pragma once
#include <array>

namespace franka {

struct RobotState {
  // Pose of the end effector (flange + hand) in the base frame O: a 4x4 homogeneous transform,
  // column-major, as in libfranka.
  std::array<double, 16> O_T_EE{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.3, 0.0, 0.5, 1};
  // The last commanded end-effector twist in O: [vx, vy, vz (m/s), wx, wy, wz (rad/s)].
  std::array<double, 6> O_dP_EE_c{};
};

}  // namespace franka
