#include "seegrasp/control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "seegrasp/control/motion_limiter.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::control {

namespace {

constexpr const char* kBadDt = "dt not finite or <= 0";

// What an observation gave this tick, before the limiter.
struct Evaluation {
  Status status = Status::Fault;
  const char* reason = "";
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s, camera frame, unsaturated
  double yaw_rate = 0.0;                               // rad/s, unsaturated
  double width_fraction = 1.0;                         // n in [0, 1]
};

const char* no_detection_reason(vision::DetectionStatus status) {
  switch (status) {
    case vision::DetectionStatus::Empty:
      return "no detection: empty";
    case vision::DetectionStatus::TooSmall:
      return "no detection: disc too small";
    case vision::DetectionStatus::OutOfView:
      return "no detection: out of view";
    default:
      return "invalid detection";
  }
}

// Copies an iconic image into the policy's buffer, converting between 1 and 3 equal channels.
// A plain loop: cv::cvtColor may use scratch memory, and the tick must not allocate.
void copy_iconic(const cv::Mat& from, cv::Mat& to) {
  if (from.channels() == to.channels()) {
    from.copyTo(to);
    return;
  }
  for (int r = 0; r < from.rows; ++r) {
    const std::uint8_t* in = from.ptr<std::uint8_t>(r);
    std::uint8_t* out = to.ptr<std::uint8_t>(r);
    if (from.channels() == 1) {
      for (int c = 0; c < from.cols; ++c) out[3 * c] = out[3 * c + 1] = out[3 * c + 2] = in[c];
    } else {
      for (int c = 0; c < from.cols; ++c) {
        out[c] = static_cast<std::uint8_t>((in[3 * c] + in[3 * c + 1] + in[3 * c + 2] + 1) / 3);
      }
    }
  }
}

// The config with max_width resolved against what the policy was trained for, and that setup.
struct Resolved {
  ControllerConfig config;
  nn::ModelSetup setup;
  bool recorded = false;
};

Resolved resolve(const ControllerConfig& given, const std::optional<nn::ModelSetup>& recorded,
                 const std::string& name) {
  Resolved r;
  r.config = given;
  if (recorded) {
    recorded->validate();
    r.setup = *recorded;
    r.recorded = true;
    const double trained = recorded->gripper_max_width;
    if (!given.max_width) {
      r.config.max_width = trained;
    } else if (std::abs(*given.max_width - trained) > 1e-9 * std::max(1.0, trained)) {
      std::ostringstream out;
      out << "ControllerConfig.max_width = " << *given.max_width << " m contradicts " << name
          << ", which was trained for gripper_max_width = " << trained
          << " m (its width output n = 1 stands for that opening): leave max_width unset to "
             "take the model's value, or use a model trained for "
          << *given.max_width << " m";
      throw ConfigError(out.str());
    }
  } else {
    if (!given.max_width) {
      throw ConfigError("ControllerConfig.max_width is unset: expected the gripper's opening in "
                        "m (> 0), since " + name + " records no setup to take it from");
    }
    r.setup.gripper_max_width = *given.max_width;
  }
  if (r.config.object_width > *r.config.max_width) {
    std::ostringstream out;
    out << "ControllerConfig.object_width = " << r.config.object_width
        << " m is wider than the gripper opening " << name << " works with (max_width = "
        << *r.config.max_width << " m): expected an object the gripper can hold";
    throw ConfigError(out.str());
  }
  r.config.validate();
  return r;
}

// The model's target disc, or for a per-camera-target model the disc of the configured camera.
vision::TargetImageConfig target_disc(const nn::ModelSetup& setup, const ControllerConfig& config) {
  const vision::TargetImageConfig trained{.radius_fraction = setup.target_radius_fraction};
  if (!setup.per_camera_target()) return trained;
  const double fov = config.camera_fov_deg
                         ? *config.camera_fov_deg
                         : 0.5 * (setup.camera_fov_deg_min + setup.camera_fov_deg_max);
  try {
    return vision::target_for_camera(trained, setup.target_reference_fov_deg, fov);
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("ControllerConfig.camera_fov_deg: ") + e.what());
  }
}

}  // namespace

struct Controller::Impl {
  ControllerConfig config;  // max_width resolved
  double max_width = 0.0;   // m, *config.max_width
  nn::ModelSetup setup;
  bool setup_recorded = false;
  std::unique_ptr<Policy> policy;
  vision::IconicConfig iconic;
  nn::LabelNormalization normalization;
  MotionLimiter limiter;
  // The yaw rate as a vector along the optical axis (z), so the same limiter bounds it.
  MotionLimiter yaw_limiter;
  cv::Mat input;  // the policy's current image, drawn into in place
  cv::Mat target;  // the policy's target image, as last set
  double width = 0.0;
  bool converged = false;
  std::uint64_t sequence = 0;

  Impl(std::unique_ptr<Policy> p, const ControllerConfig& c)
      : config(c),
        max_width(*c.max_width),
        policy(std::move(p)),
        limiter(MotionLimits{c.max_speed, c.max_accel, c.max_jerk}),
        yaw_limiter(MotionLimits{c.max_yaw_rate, c.max_yaw_accel, c.max_yaw_jerk}),
        width(max_width) {}

  // Draws `observation` into `input`; returns the reason it could not (nullptr when it could) and
  // sets `fault` when that is bad data rather than no detection.
  const char* render(const Observation& observation, bool& fault) {
    fault = false;
    switch (observation.kind()) {
      case Observation::Kind::None:
        return observation.reason();
      case Observation::Kind::Invalid:
        fault = true;
        return observation.reason();
      case Observation::Kind::Circle: {
        const vision::Detection d = vision::render_iconic_from_circle(
            observation.circle(), observation.source_size(), iconic, input);
        if (d.detected()) return nullptr;
        fault = d.status == vision::DetectionStatus::InvalidInput;
        return no_detection_reason(d.status);
      }
      case Observation::Kind::Iconic: {
        const cv::Mat& image = observation.iconic();
        if (image.rows != iconic.size || image.cols != iconic.size) {
          fault = true;
          return "iconic image is not the model's input size";
        }
        copy_iconic(image, input);
        return nullptr;
      }
    }
    fault = true;
    return "unknown observation";
  }

  Evaluation evaluate(const Observation& observation) {
    Evaluation e;
    try {
      bool fault = false;
      if (const char* why = render(observation, fault)) {
        e.status = fault ? Status::Fault : Status::NoTarget;
        e.reason = why;
        return e;
      }
      const PolicyOutput out = policy->act(input);
      const std::array<float, 4>& raw = out.raw;
      for (float x : raw) {
        if (!std::isfinite(x)) {
          e.reason = "non-finite network output";
          return e;
        }
      }
      if (!std::isfinite(out.yaw_rate)) {
        e.reason = "non-finite network output";
        return e;
      }
      e.yaw_rate = out.yaw_rate;
      const std::array<double, 4> physical = normalization.to_physical(raw);
      e.velocity = Eigen::Vector3d(physical[0], physical[1], physical[2]);
      if (!e.velocity.allFinite() || !std::isfinite(physical[3])) {
        e.reason = "non-finite network output";
        return e;
      }
      // A network slightly outside its training range must not open past max_width or close
      // past object_width.
      e.width_fraction = std::clamp(physical[3], 0.0, 1.0);
      e.status = Status::Approaching;
      e.reason = "following the network";
    } catch (...) {
      e = Evaluation{};
      e.reason = "policy failed";
    }
    return e;
  }
};

Controller::Controller(std::unique_ptr<Policy> policy, const ControllerConfig& config) {
  config.validate();
  if (!policy) throw ConfigError("Controller: policy is null: expected a policy");
  const Resolved resolved = resolve(config, policy->setup(), policy->describe());
  impl_ = std::make_unique<Impl>(std::move(policy), resolved.config);
  impl_->setup = resolved.setup;
  impl_->setup_recorded = resolved.recorded;
  impl_->iconic = impl_->policy->input();
  impl_->iconic.validate();
  impl_->normalization = impl_->policy->label_normalization();
  impl_->normalization.validate();
  // The buffers are made here, at their final size, so that no tick has to.
  impl_->input = cv::Mat::zeros(impl_->iconic.size, impl_->iconic.size,
                                CV_MAKETYPE(CV_8U, impl_->iconic.channels));
  // The disc the network was trained to drive toward, not a default that may differ from it.
  vision::render_target_image(impl_->iconic, target_disc(impl_->setup, impl_->config),
                              impl_->target);
  impl_->policy->set_target(impl_->target);
}

Controller::~Controller() = default;
Controller::Controller(Controller&&) noexcept = default;
Controller& Controller::operator=(Controller&&) noexcept = default;

void Controller::set_target(const Observation& target) {
  const Impl& checked = impl("set_target");
  (void)checked;
  cv::Mat image = cv::Mat::zeros(impl_->input.size(), impl_->input.type());
  std::swap(image, impl_->input);  // render() draws into `input`; keep the tick's buffer intact
  bool fault = false;
  const char* why = impl_->render(target, fault);
  std::swap(image, impl_->input);
  if (why) {
    std::ostringstream out;
    out << "Controller::set_target: the target observation is not usable (" << why
        << "): expected a detection inside the image";
    throw ConfigError(out.str());
  }
  impl_->policy->set_target(image);
  impl_->target = std::move(image);
}

Command Controller::tick(const Observation& current, double dt) noexcept {
  Command command;
  if (!impl_) {
    command.status = Status::Fault;
    command.reason = "controller moved from";
    return command;
  }
  Impl& s = *impl_;
  const ControllerConfig& c = s.config;
  const bool dt_ok = dt > 0.0 && std::isfinite(dt);
  const double h = dt_ok ? dt : c.period_s;

  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double yaw_target = 0.0;        // every status but Approaching stops the turn too
  double width_target = s.width;  // hold unless told otherwise
  if (s.converged) {
    // Latched: the observation no longer matters, the network is not even run.
    command.status = dt_ok ? Status::Converged : Status::Fault;
    command.reason = dt_ok ? "converged: stopping and closing" : kBadDt;
    width_target = c.object_width;
  } else if (!dt_ok) {
    command.status = Status::Fault;
    command.reason = kBadDt;
  } else {
    Evaluation e = s.evaluate(current);
    command.status = e.status;
    command.reason = e.reason;
    if (e.status == Status::Approaching) {
      saturate(e.velocity, c.max_speed);
      // Paper §5.5: below 1 mm per tick the arm stops and the gripper closes, in this tick; a
      // hand still turning toward the grasp axis waits.
      if (c.stop_speed > 0.0 && e.velocity.norm() < c.stop_speed &&
          std::abs(e.yaw_rate) <= c.stop_yaw_rate) {
        s.converged = true;
        command.status = Status::Converged;
        command.reason = "speed below stop_speed";
        width_target = c.object_width;
      } else {
        target = e.velocity;
        yaw_target = e.yaw_rate;
        width_target = c.object_width + e.width_fraction * (s.max_width - c.object_width);
      }
    }
  }

  s.limiter.step(target, h);
  s.yaw_limiter.step(Eigen::Vector3d(0.0, 0.0, yaw_target), h);
  const double max_step = c.max_width_speed * h;
  s.width += std::clamp(width_target - s.width, -max_step, max_step);
  s.width = std::clamp(s.width, 0.0, s.max_width);

  command.camera_linear_velocity = s.limiter.velocity();
  command.camera_yaw_rate = s.yaw_limiter.velocity().z();
  command.gripper_width = s.width;
  command.sequence = ++s.sequence;
  return command;
}

void Controller::reset() noexcept {
  if (!impl_) return;
  impl_->limiter.reset();
  impl_->yaw_limiter.reset();
  impl_->width = impl_->max_width;
  impl_->converged = false;
}

const Controller::Impl& Controller::impl(const char* what) const {
  if (!impl_) {
    throw Error(std::string("Controller::") + what +
                ": this Controller was moved from; use the one it was moved to");
  }
  return *impl_;
}

const ControllerConfig& Controller::config() const { return impl("config").config; }
const nn::ModelSetup& Controller::setup() const { return impl("setup").setup; }
bool Controller::setup_recorded() const { return impl("setup_recorded").setup_recorded; }
vision::IconicConfig Controller::iconic_config() const { return impl("iconic_config").iconic; }
const Policy& Controller::policy() const { return *impl("policy").policy; }
const cv::Mat& Controller::last_input() const { return impl("last_input").input; }
const cv::Mat& Controller::target_image() const { return impl("target_image").target; }
bool Controller::converged() const noexcept { return impl_ && impl_->converged; }

}  // namespace seegrasp::control
