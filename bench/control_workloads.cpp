#include "control_workloads.hpp"

#include <cmath>

#include "seegrasp/nn/model.hpp"

namespace seegrasp::bench {

nn::LabelNormalization bench_labels() {
  nn::LabelNormalization n;
  n.action_min = {-0.5, -0.5, -0.5, 0.0};
  n.action_max = {0.5, 0.5, 0.5, 1.0};
  return n;
}

control::Observation moving_detection(int i) {
  return control::Observation::from_circle(
      {320 + 40 * std::sin(0.05 * i), 240 + 30 * std::cos(0.07 * i)}, 60 + 10 * std::sin(0.03 * i),
      {640, 480});
}

namespace {

control::Controller make_controller(const char* preset, bool bf16_head) {
  nn::Model model = nn::Model::random(nn::Architecture::preset(preset), 1);
  model.label_normalization = bench_labels();
  model.setup = nn::ModelSetup{};  // random weights, but a setup so that nothing is assumed
  control::ControllerConfig config;
  config.inference_threads = 1;
  config.head_precision = bf16_head ? nn::HeadPrecision::Bf16 : nn::HeadPrecision::F32;
  config.stop_speed = 0.0;
  return control::Controller::from_model(std::move(model), config, preset);
}

}  // namespace

ControllerTick::ControllerTick(const char* preset, bool bf16_head)
    : controller_(make_controller(preset, bf16_head)) {
  for (int i = 0; i < 3; ++i) controller_.tick(moving_detection(i), 0.04);
}

control::Command ControllerTick::tick() { return controller_.tick(moving_detection(i_++), 0.04); }

control::FilteredCommand FilterSteps::step() {
  if (i_ == 0) command_.status = control::Status::Approaching;
  if (i_ % 40 == 0) {
    ++command_.sequence;
    command_.camera_linear_velocity = Eigen::Vector3d(
        0.3 * std::sin(0.01 * i_), 0.2 * std::cos(0.013 * i_), (i_ / 40) % 2 ? 0.2 : -0.2);
  }
  ++i_;
  return filter_.update(command_, Eigen::Matrix3d::Identity(), 1e-3);
}

}  // namespace seegrasp::bench
