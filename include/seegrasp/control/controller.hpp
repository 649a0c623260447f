#pragma once
// The controller an integrator calls every camera frame (~25 Hz): iconic image -> network ->
// a velocity and gripper width that are always finite and within the configured limits.
//
//   tick(observation, dt):
//     observation -> iconic image (vision's renderer, into the controller's own buffer)
//       -> policy (the network, its target branch cached)      -> 4 raw outputs (+ a yaw rate)
//       -> de-normalised with the model's stored label ranges   -> v (m/s, camera frame), n
//       -> whole-vector saturation to max_speed
//       -> |v| < stop_speed and |yaw rate| <= stop_yaw_rate? latch Converged: v, yaw -> 0,
//          width -> object_width
//       -> MotionLimiter (speed, acceleration, jerk; motion_limiter.hpp); the yaw rate through
//          its own, with the max_yaw_* limits (every status but Approaching ramps it to zero)
//       -> width w_s + clamp(n, 0, 1) (w_max - w_s), rate-limited to max_width_speed
//
// Status (command.hpp): Approaching follows the network. Converged (latched until reset()) ramps
// the velocity to zero and closes the gripper to object_width, starting in the tick that saw the
// network's speed drop below stop_speed. NoTarget (no detection) ramps to zero and holds the
// width. Fault (bad data) ramps to zero and holds the width; after convergence a bad dt still
// reports Fault for its tick, then Converged again. The ramps are the limiter's, so they obey
// the same acceleration and jerk bounds.
//
// Time steps: dt is the time since the previous tick (s), ideally the difference of the frames'
// capture times. dt <= 0 or not finite is a Fault; that tick integrates its ramp with
// config.period_s instead. The limits hold for the time steps the controller integrated with.
//
// Allocation and exceptions: tick() is noexcept (bad data becomes Fault, an exception from the
// policy becomes Fault "policy failed") and allocates nothing after the first call. A
// moved-from Controller ticks Fault "controller moved from", reset() does nothing, and the
// accessors throw Error saying it was moved from.
// Threading: one Controller is used by one thread at a time (AsyncController runs it on its
// own). Frames: velocities are in the camera frame, the frame the model's velocity labels
// were recorded in (the eye-in-hand camera's); rotate them into the robot's base frame with the
// CommandFilter.
//
// The model's setup (nn/model_setup.hpp): a model written by `seegrasp train` records the
// gripper opening its width output stands for, the target disc and the camera FOV it was trained
// with. load() takes max_width and the target disc from there (ControllerConfig::max_width unset,
// the default) and refuses a config whose max_width contradicts it. A model file written before the
// setup was recorded loads with a warning (core/warning.hpp) and the documented defaults of
// nn::ModelSetup (docs/model_format.md), or with the max_width the config gives.
//
// C++17: this header and everything it includes compile as C++17 (ROS 2 Humble's and libfranka's
// standard). Building a model in memory for from_model needs nn/model.hpp, which is C++20.
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "seegrasp/control/command.hpp"
#include "seegrasp/control/controller_config.hpp"
#include "seegrasp/control/observation.hpp"
#include "seegrasp/control/policy.hpp"
#include "seegrasp/nn/model_setup.hpp"
#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::nn {
struct Model;
}

namespace seegrasp::control {

class Controller {
 public:
  // Loads a model written by `seegrasp train` (nn::save_model) and runs it with an inference
  // session (config.inference_threads threads) whose target is the fixed target image
  // (vision/target_image.hpp) drawn with the model's target disc. Refuses a model file without
  // its architecture or label normalisation metadata (a bare PyTorch state_dict): the controller
  // could not tell the input size, pixel format or the output's units. Throws FileError or
  // FormatError naming the file; ConfigError if `config` does not validate or contradicts the
  // model's setup (the message names both values), or object_width exceeds the model's
  // gripper_max_width. Reads the file once.
  static Controller load(const std::filesystem::path& model_path,
                         const ControllerConfig& config = {});

  // The same from a model in memory (e.g. nn::Model::random for benchmarks). `name` is used in
  // messages. Throws FormatError if the model has no label normalisation, ConfigError as load().
  static Controller from_model(nn::Model model, const ControllerConfig& config = {},
                               const std::string& name = "model");
  // The same with a model shared with others (one model file read once, one controller per
  // object width, as the evaluation does). The model is only read, never changed; it may be
  // shared between controllers on different threads.
  static Controller from_model(std::shared_ptr<const nn::Model> model,
                               const ControllerConfig& config = {},
                               const std::string& name = "model");

  // Any policy (tests, baselines). Sets the policy's target to the fixed target image. Throws
  // ConfigError if `config` does not validate, `policy` is null, or its input or label
  // normalisation do not validate.
  explicit Controller(std::unique_ptr<Policy> policy, const ControllerConfig& config = {});

  ~Controller();
  Controller(Controller&&) noexcept;
  Controller& operator=(Controller&&) noexcept;

  // Replaces the target image (optional: the fixed target is the default) by `target` drawn as
  // the current observations are. Allocates. Throws ConfigError if `target` has no usable
  // detection (None, Invalid, out of view, too small) or the image does not fit the policy.
  void set_target(const Observation& target);

  // One control tick; see the file comment. Allocates nothing after the first call. A moved-from
  // Controller returns Fault "controller moved from".
  Command tick(const Observation& current, double dt) noexcept;

  // Starts a new approach: clears the Converged latch, puts the velocity state at rest and the
  // width back to max_width (gripper open). Call it with the arm at rest and the gripper open.
  void reset() noexcept;

  // The configuration in use: the one given, with max_width resolved (the model's when the
  // given one was unset). Build the CommandFilter from this one.
  const ControllerConfig& config() const;
  // What the policy was trained for: the model's recorded setup, or for an older file or a
  // policy without one, what the controller assumed (nn::ModelSetup's defaults with the
  // config's max_width).
  const nn::ModelSetup& setup() const;
  // false when setup() is an assumption (a model file that does not record it).
  bool setup_recorded() const;
  // The iconic image the policy takes (input size and channels), for Observation::from_iconic.
  vision::IconicConfig iconic_config() const;
  const Policy& policy() const;
  // The last image drawn for the policy (for logs and videos); black before the first tick.
  const cv::Mat& last_input() const;
  // The target image the policy drives toward: the model's disc (for a per-camera-target model,
  // that of ControllerConfig::camera_fov_deg) or the one set_target drew. For displays and logs.
  const cv::Mat& target_image() const;
  bool converged() const noexcept;

 private:
  struct Impl;
  const Impl& impl(const char* what) const;  // throws Error on a moved-from Controller
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::control
