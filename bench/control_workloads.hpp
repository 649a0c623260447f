#pragma once
// The controller's workloads, measured by control_benchmark and by the "control" section of
// `seegrasp bench`.
#include "seegrasp/control/command.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/control/observation.hpp"
#include "seegrasp/nn/label_normalization.hpp"

namespace seegrasp::bench {

// Labels of +-0.5 m/s and a width of 0..1, for random-weight networks.
nn::LabelNormalization bench_labels();

// Detections that move a little every tick, as a real approach does.
control::Observation moving_detection(int i);

// One 25 Hz Controller::tick with a random-weight network of `preset` on one thread (the robot's
// loop has the other core). stop_speed is 0, so it never latches Converged and keeps running the
// network. Three ticks of warm-up at construction.
class ControllerTick {
 public:
  ControllerTick(const char* preset, bool bf16_head);
  control::Command tick();

 private:
  control::Controller controller_;
  int i_ = 3;
};

// CommandFilter::update, one 1 kHz step, with a new 25 Hz command every 40 steps that changes a
// lot (so the limiter works).
class FilterSteps {
 public:
  control::FilteredCommand step();

 private:
  control::CommandFilter filter_{control::ControllerConfig{.max_width = 0.08}};
  control::Command command_;
  int i_ = 0;
};

}  // namespace seegrasp::bench
