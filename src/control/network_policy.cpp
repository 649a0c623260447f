#include "network_policy.hpp"

#include "seegrasp/control/controller.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::control {

namespace {

// Refused before the session is built, so the message says what the controller needs and why.
std::unique_ptr<const nn::Model> checked(nn::Model model, const std::string& name) {
  if (model.architecture.input_size == 0) {
    throw FormatError(name +
                      ": no architecture metadata (input size, pixel format): the controller "
                      "cannot tell which images the network takes; use a model written by "
                      "seegrasp train");
  }
  if (!model.label_normalization) {
    throw FormatError(name +
                      ": no label normalisation metadata (action_min, action_max): the "
                      "controller cannot map the network's outputs to m/s and a width; use a "
                      "model written by seegrasp train");
  }
  return std::make_unique<const nn::Model>(std::move(model));
}

nn::ImageView view_of(const cv::Mat& image) {
  return nn::ImageView{image.data, image.rows, image.cols, image.channels(),
                       static_cast<std::ptrdiff_t>(image.step)};
}

}  // namespace

NetworkPolicy::NetworkPolicy(nn::Model model, const nn::InferenceOptions& options, std::string name)
    : model_(checked(std::move(model), name)), session_(*model_, options), name_(std::move(name)) {}

vision::IconicConfig NetworkPolicy::input() const {
  vision::IconicConfig c;
  c.size = model_->architecture.input_size;
  c.channels = model_->architecture.input_channels();
  return c;
}

nn::LabelNormalization NetworkPolicy::label_normalization() const {
  return *model_->label_normalization;
}

void NetworkPolicy::set_target(const cv::Mat& target) {
  session_.set_target(view_of(target), "target image");
}

std::array<float, 4> NetworkPolicy::predict(const cv::Mat& current) {
  return session_.predict(view_of(current));
}

Controller Controller::from_model(nn::Model model, const ControllerConfig& config,
                                  const std::string& name) {
  config.validate();
  const nn::InferenceOptions options{
      .threads = config.inference_threads,
      .head_precision = config.head_precision};
  return Controller(std::make_unique<NetworkPolicy>(std::move(model), options, name), config);
}

Controller Controller::load(const std::string& model_path, const ControllerConfig& config) {
  config.validate();  // before reading a large file
  return from_model(nn::load_model(model_path), config, model_path);
}

}  // namespace seegrasp::control
