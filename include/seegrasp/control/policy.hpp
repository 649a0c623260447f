#pragma once
// What the Controller needs from a policy: an iconic image in, four raw outputs out. The
// network-backed policy (Controller::load) is the one integrators use; the interface lets tests,
// baselines and other learned models run through the same limiter chain and status logic.
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "seegrasp/nn/label_normalization.hpp"
#include "seegrasp/nn/model_setup.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::nn {
struct Model;  // nn/model.hpp (C++20); these headers stay C++17 (docs/integration.md)
}  // namespace seegrasp::nn

namespace seegrasp::control {

// What a policy gives for one image (Policy::act).
struct PolicyOutput {
  std::array<float, 4> raw{};  // [vx, vy, vz, width], normalised as predict()'s
  // rad/s, the camera's rotation about its optical axis (command.hpp's sign), in physical units;
  // 0 for a policy that does not turn the hand.
  double yaw_rate = 0.0;
};

// The iconic image a network model takes: its input size and pixel format, and the shape its
// setup records (the disc, or the moment ellipse for a model that turns the hand; a model
// without a setup: the disc). What every policy built on a model (the Controller's network,
// DAgger's mixture, evaluation's probe) must draw, or the network sees another image than it was
// trained on.
vision::IconicConfig iconic_input_of(const nn::Model& model);

class Policy {
 public:
  virtual ~Policy() = default;

  // The iconic image this policy takes (side in px, 1 or 3 equal channels). Constant.
  virtual vision::IconicConfig input() const = 0;

  // How raw outputs map back to [vx, vy, vz] in m/s (camera frame) and the normalised width
  // (1 = open at max_width, 0 = closed to object_width). Constant.
  virtual nn::LabelNormalization label_normalization() const = 0;

  // What the policy was trained for (gripper_max_width, target disc, camera FOV), when it knows:
  // the Controller then takes max_width and the target disc from it and refuses a config that
  // contradicts it. nullopt (the default): ControllerConfig::max_width must be set, and the
  // target disc is vision::TargetImageConfig's default. Constant.
  virtual std::optional<nn::ModelSetup> setup() const { return std::nullopt; }

  // Sets the target image: CV_8UC(input().channels), input().size square, 0 = black, 255 =
  // white. May allocate. Throws ConfigError for an image of the wrong type or size.
  virtual void set_target(const cv::Mat& target) = 0;

  // Raw outputs [vx, vy, vz, width] (normalised; nominally in [0, 1]) for the current image, of
  // the same type as the target's. Called from the control tick: must allocate nothing after
  // the first call. May throw; the Controller reports that as a Fault and never rethrows.
  virtual std::array<float, 4> predict(const cv::Mat& current) = 0;

  // What the Controller calls each tick: predict()'s outputs and, for a policy that turns the
  // hand (overrides this), a yaw rate. The default: predict() with no rotation. Same rules as
  // predict(): no allocation after the first call; may throw (a Fault).
  virtual PolicyOutput act(const cv::Mat& current) { return PolicyOutput{predict(current), 0.0}; }

  // A short description for logs, e.g. the model file's name.
  virtual std::string describe() const = 0;
};

}  // namespace seegrasp::control
