#include "seegrasp/eval/expert_policy.hpp"

#include <algorithm>
#include <cmath>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/expert/expert_label.hpp"

namespace seegrasp::eval {

ExpertPolicy::ExpertPolicy(const vision::IconicConfig& input,
                           const expert::ExpertFieldConfig& field, double velocity_limit,
                           const GroundTruth* truth, bool feed_forward)
    : input_(input),
      field_(field),
      limit_(velocity_limit),
      truth_(truth),
      feed_forward_(feed_forward) {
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
  // Exactly what the generator records as the label (the same normalisation as
  // label_normalization()).
  last_ = expert::expert_label(field_, limit_,
                               {.camera_p_goal = truth_->camera_p_goal,
                                .object_radius = truth_->ball_radius,
                                .camera_v_object = truth_->camera_v_ball},
                               feed_forward_)
              .normalized;
  return last_;
}

control::PolicyOutput ExpertPolicy::act(const cv::Mat& current) {
  std::array<float, 4> raw = predict(current);
  if (!turn_hand) return {raw, 0.0};
  // The generator's turning expert (expert/hand_turn.hpp), on the same normalised labels.
  const nn::LabelNormalization n = label_normalization();
  const std::array<double, 4> physical = n.to_physical(raw);
  expert::ExpertCommand command{Eigen::Vector3d(physical[0], physical[1], physical[2]),
                                physical[3]};
  const double rate =
      expert::apply_hand_turn(command, truth_->grasp_axis_angle, truth_->camera_p_goal);
  if (command.velocity.z() != physical[2]) {
    raw = n.to_normalized({physical[0], physical[1], command.velocity.z(), physical[3]});
  }
  if (command.width_fraction != physical[3]) raw[3] = 1.0f;
  last_ = raw;
  return {raw, rate};
}

}  // namespace seegrasp::eval
