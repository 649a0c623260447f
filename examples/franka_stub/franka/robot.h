// STAND-IN for libfranka's franka/robot.h (see README.md in this folder): not libfranka.
// Same call shape as franka::Robot::control with a Cartesian-velocity callback; behind it a toy
// that integrates the command at 1 kHz in real time and checks it as the Panda would.
#pragma once
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>

#include "franka/control_types.h"
#include "franka/duration.h"
#include "franka/exception.h"
#include "franka/robot_state.h"

namespace franka {

class Robot {
 public:
  explicit Robot(const std::string& /*franka_address*/) {}

  // Runs the callback every millisecond until it returns MotionFinished(...). Throws
  // std::invalid_argument on a non-finite command and ControlException when the command breaks
  // the Panda's Cartesian translation limits (1.7 m/s, 13 m/s^2, 6500 m/s^3), like the robot.
  void control(std::function<CartesianVelocities(const RobotState&, Duration)> callback) {
    constexpr double kDt = 1e-3;
    std::array<double, 3> v{}, a{};
    auto next = std::chrono::steady_clock::now();
    for (bool first = true;; first = false) {
      const CartesianVelocities c = callback(state_, Duration(first ? 0 : 1));
      for (double x : c.O_dP_EE) {
        if (!std::isfinite(x)) throw std::invalid_argument("Commanded values must be finite");
      }
      double speed = 0, accel = 0, jerk = 0;
      std::array<double, 3> a_new{};
      for (int i = 0; i < 3; ++i) {
        a_new[i] = (c.O_dP_EE[i] - v[i]) / kDt;
        speed += c.O_dP_EE[i] * c.O_dP_EE[i];
        accel += a_new[i] * a_new[i];
        jerk += (a_new[i] - a[i]) * (a_new[i] - a[i]) / (kDt * kDt);
      }
      if (std::sqrt(speed) > 1.7) throw ControlException("cartesian_velocity_violation");
      if (std::sqrt(accel) > 13.0) {
        throw ControlException("cartesian_motion_generator_velocity_discontinuity");
      }
      if (std::sqrt(jerk) > 6500.0) {
        throw ControlException("cartesian_motion_generator_acceleration_discontinuity");
      }
      for (int i = 0; i < 3; ++i) {
        v[i] = c.O_dP_EE[i];
        a[i] = a_new[i];
        state_.O_T_EE[12 + i] += v[i] * kDt;
        state_.O_dP_EE_c[i] = v[i];
      }
      if (c.motion_finished) return;
      next += std::chrono::microseconds(1000);
      std::this_thread::sleep_until(next);
    }
  }

  RobotState readOnce() const { return state_; }

 private:
  RobotState state_;
};

}  // namespace franka
