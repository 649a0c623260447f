// STAND-IN for libfranka's franka/exception.h (see README.md in this folder): not libfranka.
#pragma once
#include <stdexcept>
#include <string>

namespace franka {

struct Exception : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Thrown by Robot::control when the robot stops a motion (a reflex, a discontinuity).
struct ControlException : public Exception {
  using Exception::Exception;
};

}  // namespace franka
