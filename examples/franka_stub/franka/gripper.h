// STAND-IN for libfranka's franka/gripper.h (see README.md in this folder): not libfranka.
#pragma once
#include <atomic>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>

namespace franka {

class Gripper {
 public:
  explicit Gripper(const std::string& /*franka_address*/) {}

  bool homing() { return move(0.08, 0.1); }

  // Moves the fingers to `width` (m) at `speed` (m/s) and returns when they stop: it BLOCKS for
  // |width - current| / speed, which is why a streamed width needs seegrasp's WidthStreamer.
  bool move(double width, double speed) {
    const double w = width < 0 ? 0 : (width > 0.08 ? 0.08 : width);
    const double seconds = std::abs(w - width_.load()) / (speed > 0 ? speed : 0.1);
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    width_ = w;
    return true;
  }

  // Closes on an object with `force` (N); true if the final width is within the tolerances.
  bool grasp(double width, double speed, double /*force*/, double epsilon_inner = 0.005,
             double epsilon_outer = 0.005) {
    move(width, speed);
    return width_ >= width - epsilon_inner && width_ <= width + epsilon_outer;
  }

  double width() const { return width_.load(); }  // stand-in for readOnce().width

 private:
  std::atomic<double> width_{0.08};
};

}  // namespace franka
