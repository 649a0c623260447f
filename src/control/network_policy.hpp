#pragma once
// The Policy behind Controller::load: a model and an inference session that caches the target
// branch (nn/inference_session.hpp). Internal to the control module.
#include <memory>
#include <string>

#include "seegrasp/control/policy.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::control {

class NetworkPolicy final : public Policy {
 public:
  // Throws FormatError naming `name` when the model lacks its input size or label
  // normalisation; ConfigError when the model or the options do not validate.
  NetworkPolicy(std::shared_ptr<const nn::Model> model, const nn::InferenceOptions& options,
                std::string name);

  vision::IconicConfig input() const override;
  nn::LabelNormalization label_normalization() const override;
  std::optional<nn::ModelSetup> setup() const override { return model_->setup; }
  void set_target(const cv::Mat& target) override;
  std::array<float, 4> predict(const cv::Mat& current) override;
  // predict() and the yaw output in rad/s (LabelNormalization::yaw_to_physical); 0 for a model
  // without one.
  PolicyOutput act(const cv::Mat& current) override;
  std::string describe() const override { return name_; }

 private:
  // On the heap so that its address, which the session keeps, survives moves of the policy;
  // shared with other controllers made from the same model.
  std::shared_ptr<const nn::Model> model_;
  nn::InferenceSession session_;
  std::string name_;
};

}  // namespace seegrasp::control
