#pragma once
// Policies for tests: the Controller's logic without a network. Each allocates nothing in
// predict(), so the allocation test can use them too.
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

#include "seegrasp/control/policy.hpp"
#include "seegrasp/core/rng.hpp"

namespace seegrasp::control::testing {

// Label ranges like a trained model's: velocities in [-0.5, 0.5] m/s, width fraction in [0, 1].
inline nn::LabelNormalization test_normalization() {
  nn::LabelNormalization n;
  n.action_min = {-0.5, -0.5, -0.5, 0.0};
  n.action_max = {0.5, 0.5, 0.5, 1.0};
  return n;
}

inline nn::ModelSetup franka_hand() {
  nn::ModelSetup s;
  s.gripper_max_width = 0.08;
  return s;
}

// Raw outputs from a callback (scripted, random, or reading a simulated world).
class FakePolicy : public Policy {
 public:
  using Output = std::function<std::array<float, 4>(const cv::Mat&)>;

  FakePolicy(int size, int channels, Output output)
      : size_(size), channels_(channels), output_(std::move(output)) {}

  vision::IconicConfig input() const override {
    vision::IconicConfig c;
    c.size = size_;
    c.channels = channels_;
    c.shape = shape;
    return c;
  }
  nn::LabelNormalization label_normalization() const override { return test_normalization(); }
  std::optional<nn::ModelSetup> setup() const override { return trained_for; }
  void set_target(const cv::Mat& target) override {
    if (target.rows != size_ || target.cols != size_ || target.channels() != channels_) {
      throw std::invalid_argument("FakePolicy::set_target: wrong image");
    }
    ++targets_set;
  }
  std::array<float, 4> predict(const cv::Mat& current) override {
    ++predictions;
    last_mean = 0.0;
    // Touch the image so a bad buffer would show under the sanitizers.
    for (int r = 0; r < current.rows; r += 7) last_mean += current.ptr<std::uint8_t>(r)[0];
    return output_(current);
  }
  // With `yaw` set, a policy that turns the hand: act() adds its rate (rad/s).
  PolicyOutput act(const cv::Mat& current) override {
    std::array<float, 4> raw = predict(current);
    return PolicyOutput{raw, yaw ? yaw() : 0.0};
  }
  std::string describe() const override { return "fake policy"; }
  std::function<double()> yaw{};
  // What the policy's input draws of a detection (a model's ModelSetup::iconic_shape).
  vision::IconicShape shape = vision::IconicShape::Disc;

  // What it was "trained for": the Franka Hand's opening and the default target disc; reset it
  // to give the ControllerConfig's max_width the say.
  std::optional<nn::ModelSetup> trained_for = franka_hand();
  int targets_set = 0;
  long predictions = 0;
  double last_mean = 0.0;

 private:
  int size_, channels_;
  Output output_;
};

// The raw output for a physical command under test_normalization().
inline std::array<float, 4> raw_for(double vx, double vy, double vz, double width_fraction) {
  const nn::LabelNormalization n = test_normalization();
  const double p[4] = {vx, vy, vz, width_fraction};
  std::array<float, 4> raw{};
  for (int i = 0; i < 4; ++i) {
    raw[i] = static_cast<float>((p[i] - n.action_min[i]) / (n.action_max[i] - n.action_min[i]));
  }
  return raw;
}

}  // namespace seegrasp::control::testing
