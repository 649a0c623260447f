#pragma once
// The robot side of one control period, as an integrator's 1 kHz loop runs it (private to
// seegrasp::eval): the period's command reaches the loop after the latency, the CommandFilter turns
// the latest command into a base-frame velocity every millisecond, each physics step (4 ms at
// 250 Hz) holds the mean of its milliseconds, and, while servoing, the fingers follow the filter's
// width (virtual: set; physical: move(width, max_width_speed), as a WidthStreamer would).
#include <deque>
#include <functional>
#include <utility>

#include "seegrasp/control/command.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller_config.hpp"
#include "seegrasp/eval/metrics.hpp"
#include "seegrasp/sim/world.hpp"

namespace seegrasp::eval::detail {

class ArmDriver {
 public:
  // Throws ConfigError if the physics rate does not divide the 1 kHz loop's milliseconds.
  ArmDriver(sim::World& world, const control::ControllerConfig& config, double latency_s);

  enum class Fingers { Follow, Leave };
  // Where a command comes from: a camera frame (the controller's output: it reaches the 1 kHz loop
  // after the latency) or the integrator's own program (the lift and the hold: no camera in its
  // path, so it takes over at once and what was still in flight is dropped).
  enum class Origin { Camera, Program };
  // Runs the period that follows `command` (the controller's output for this tick). `after_step`
  // runs after every physics step; it returns true to stop the period early. Returns the mean of
  // the period's 1 kHz outputs (m/s, base frame) and whether it was stopped.
  struct Period {
    Eigen::Vector3d mean_velocity = Eigen::Vector3d::Zero();
    bool stopped = false;
  };
  Period run(const control::Command& command, Fingers fingers,
             const std::function<bool()>& after_step, Origin origin = Origin::Camera);

  const MotionPeaks& command_peaks() const { return peaks_; }

 private:
  sim::World& world_;
  control::ControllerConfig config_;
  control::CommandFilter filter_;
  int ms_per_tick_ = 40, ms_per_substep_ = 4;
  long latency_ms_ = 0;
  long tick_ = 0;
  std::deque<std::pair<long, control::Command>> in_flight_;  // (ready at ms, command)
  control::Command available_;                                // what the 1 kHz loop has
  MotionPeaks peaks_;
};

}  // namespace seegrasp::eval::detail
