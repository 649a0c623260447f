// STAND-IN for libfranka's franka/duration.h (see README.md in this folder): not libfranka.
#pragma once
#include <cstdint>

namespace franka {

// Time since the previous control callback; 0 on the first call of a motion.
class Duration {
 public:
  Duration() = default;
  explicit Duration(std::uint64_t milliseconds) : ms_(milliseconds) {}
  double toSec() const noexcept { return static_cast<double>(ms_) * 1e-3; }
  std::uint64_t toMSec() const noexcept { return ms_; }

 private:
  std::uint64_t ms_ = 0;
};

}  // namespace franka
