#include "network_policy.hpp"

#include <sstream>

#include "seegrasp/control/controller.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/warning.hpp"

namespace seegrasp::control {

namespace {

// Refused before the session is built, so the message says what the controller needs and why.
std::shared_ptr<const nn::Model> checked(std::shared_ptr<const nn::Model> model,
                                         const std::string& name) {
  if (!model) throw ConfigError(name + ": the model is null: expected a model");
  if (model->architecture.input_size == 0) {
    throw FormatError(name +
                      ": no architecture metadata (input size, pixel format): the controller "
                      "cannot tell which images the network takes; use a model written by "
                      "seegrasp train");
  }
  if (!model->label_normalization) {
    throw FormatError(name +
                      ": no label normalisation metadata (action_min, action_max): the "
                      "controller cannot map the network's outputs to m/s and a width; use a "
                      "model written by seegrasp train");
  }
  return model;
}

nn::ImageView view_of(const cv::Mat& image) {
  return nn::ImageView{image.data, image.rows, image.cols, image.channels(),
                       static_cast<std::ptrdiff_t>(image.step)};
}

}  // namespace

NetworkPolicy::NetworkPolicy(std::shared_ptr<const nn::Model> model,
                             const nn::InferenceOptions& options, std::string name)
    : model_(checked(std::move(model), name)), session_(*model_, options), name_(std::move(name)) {}

vision::IconicConfig iconic_input_of(const nn::Model& model) {
  vision::IconicConfig c;
  c.size = model.architecture.input_size;
  c.channels = model.architecture.input_channels();
  if (model.setup) {
    c.shape = model.setup->iconic_shape;
    c.min_elongation = model.setup->min_elongation;
  }
  return c;
}

vision::IconicConfig NetworkPolicy::input() const { return iconic_input_of(*model_); }

nn::LabelNormalization NetworkPolicy::label_normalization() const {
  return *model_->label_normalization;
}

void NetworkPolicy::set_target(const cv::Mat& target) {
  session_.set_target(view_of(target), "target image");
}

std::array<float, 4> NetworkPolicy::predict(const cv::Mat& current) {
  return session_.predict(view_of(current));
}

PolicyOutput NetworkPolicy::act(const cv::Mat& current) {
  PolicyOutput out{predict(current), 0.0};
  if (model_->architecture.yaw_output) {
    const nn::LabelNormalization& n = *model_->label_normalization;
    out.yaw_rate = n.yaw_to_physical(session_.last_outputs()[nn::kYawOutput]);
  }
  return out;
}

Controller Controller::from_model(std::shared_ptr<const nn::Model> model,
                                  const ControllerConfig& config, const std::string& name) {
  config.validate();
  model = checked(std::move(model), name);
  ControllerConfig used = config;
  if (!model->setup) {
    // A file from before models recorded their setup: go on with what they were all trained
    // with then (ModelSetup's defaults), and say so.
    const nn::ModelSetup assumed;
    std::ostringstream out;
    out << name << ": the model does not record what it was trained for (written before model "
        << "files carried their setup): ";
    if (config.max_width) {
      out << "using ControllerConfig.max_width = " << *config.max_width << " m";
    } else {
      used.max_width = assumed.gripper_max_width;
      out << "assuming gripper_max_width = " << assumed.gripper_max_width << " m";
    }
    out << ", a target disc of radius " << assumed.target_radius_fraction
        << " x the image side and a camera FOV of " << assumed.camera_fov_deg_min
        << " deg, the defaults of that time (docs/model_format.md); retrain to record them";
    warn(out.str());
  }
  const nn::InferenceOptions options{
      .threads = used.inference_threads,
      .head_precision = used.head_precision};
  return Controller(std::make_unique<NetworkPolicy>(std::move(model), options, name), used);
}

Controller Controller::from_model(nn::Model model, const ControllerConfig& config,
                                  const std::string& name) {
  return from_model(std::make_shared<const nn::Model>(std::move(model)), config, name);
}

Controller Controller::load(const std::filesystem::path& model_path,
                            const ControllerConfig& config) {
  config.validate();  // before reading a large file
  return from_model(nn::load_model(model_path), config, model_path.string());
}

}  // namespace seegrasp::control
