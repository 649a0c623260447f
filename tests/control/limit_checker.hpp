#pragma once
// What the property tests measure, in one place. For consecutive outputs v_{k-1}, v_k with the
// time step dt_k the producer integrated with:
//   speed         |v_k|
//   acceleration  a_k = (v_k - v_{k-1}) / dt_k
//   jerk          (a_k - a_{k-1}) / dt_k
// (Euclidean norms), starting from rest (v_0 = a_0 = 0). A sample violates a limit when it
// exceeds it by more than a floating-point allowance: 1e-9 relative plus 1e-12 m/s, 1e-9 m/s^2
// and 1e-9 m/s^2 per step (rounding of v at ~1e-16 m/s divided by dt >= 1e-4 s stays far below).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

namespace seegrasp::control::testing {

class LimitChecker {
 public:
  LimitChecker(double max_speed, double max_accel, double max_jerk)
      : max_speed_(max_speed), max_accel_(max_accel), max_jerk_(max_jerk) {}

  // Returns an empty string, or what was violated.
  std::string add(const Eigen::Vector3d& v, double dt) {
    ++samples;
    std::string problem;
    if (!v.allFinite()) return "non-finite velocity";
    const Eigen::Vector3d a = (v - v_) / dt;
    const double speed = v.norm(), accel = a.norm(), dacc = (a - a_).norm();
    max_speed_ratio = std::max(max_speed_ratio, speed / max_speed_);
    max_accel_ratio = std::max(max_accel_ratio, accel / max_accel_);
    max_jerk_ratio = std::max(max_jerk_ratio, dacc / (max_jerk_ * dt));
    std::ostringstream out;
    if (speed > max_speed_ * (1 + 1e-9) + 1e-12) out << "speed " << speed << " > " << max_speed_;
    if (accel > max_accel_ * (1 + 1e-9) + 1e-9) out << " accel " << accel << " > " << max_accel_;
    if (dacc > max_jerk_ * dt * (1 + 1e-9) + 1e-9) {
      out << " jerk " << dacc / dt << " > " << max_jerk_ << " (dt " << dt << ")";
    }
    v_ = v;
    a_ = a;
    problem = out.str();
    if (!problem.empty()) ++violations;
    return problem;
  }
  void restart() {
    v_.setZero();
    a_.setZero();
  }

  std::uint64_t samples = 0;
  std::uint64_t violations = 0;
  double max_speed_ratio = 0.0, max_accel_ratio = 0.0, max_jerk_ratio = 0.0;

 private:
  double max_speed_, max_accel_, max_jerk_;
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_ = Eigen::Vector3d::Zero();
};

}  // namespace seegrasp::control::testing
