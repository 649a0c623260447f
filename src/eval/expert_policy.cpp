#include "seegrasp/eval/expert_policy.hpp"

#include <algorithm>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::eval {

ExpertPolicy::ExpertPolicy(const vision::IconicConfig& input,
                           const expert::ExpertFieldConfig& field, double velocity_limit,
                           const GroundTruth* truth)
    : input_(input), field_(field), limit_(velocity_limit), truth_(truth) {
  input_.validate();
  field_.validate();
  check::positive("ExpertPolicy", "velocity_limit", velocity_limit);
  if (truth_ == nullptr) throw ConfigError("ExpertPolicy: truth is null: expected a GroundTruth");
}

nn::LabelNormalization ExpertPolicy::label_normalization() const {
  // The dataset's (GeneratorConfig::action_min/max): the expert speaks the labels' language.
  return nn::LabelNormalization{{-limit_, -limit_, -limit_, 0.0}, {limit_, limit_, limit_, 1.0}};
}

std::array<float, 4> ExpertPolicy::predict(const cv::Mat&) {
  const expert::ExpertCommand c =
      expert::expert_command(field_, truth_->camera_p_goal, truth_->ball_radius);
  // Exactly what the generator records as the label: components clipped to the label range,
  // the width fraction clamped to [0, 1].
  std::array<double, 4> physical{};
  for (int i = 0; i < 3; ++i) physical[i] = std::clamp(c.velocity[i], -limit_, limit_);
  physical[3] = std::clamp(c.width_fraction, 0.0, 1.0);
  last_ = label_normalization().to_normalized(physical);
  return last_;
}

}  // namespace seegrasp::eval
