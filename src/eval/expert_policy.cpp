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

std::array<float, 4> ExpertPolicy::predict(const cv::Mat& current) {
  return act(current).raw;
}

control::PolicyOutput ExpertPolicy::act(const cv::Mat&) {
  // Exactly what the generator records as the label (the same normalisation as
  // label_normalization()), the same rules in the same order: the field, with turn_hand the
  // turning expert (expert/hand_turn.hpp) on the truth's grasp-axis angle, then the top clearance.
  expert::ExpertLabel label = expert::expert_label(field_, limit_,
                                                   {.camera_p_goal = truth_->camera_p_goal,
                                                    .object_radius = truth_->ball_radius,
                                                    .camera_v_object = truth_->camera_v_ball,
                            .top = truth_->top_clearance.pass},
                                                   feed_forward_);
  expert::ExpertCommand command{label.velocity, label.width_fraction};
  const double rate =
      turn_hand
          ? expert::apply_hand_turn(command, truth_->grasp_axis_angle, truth_->camera_p_goal)
          : 0.0;
  expert::clear_top(command, truth_->camera_p_goal, truth_->top_clearance);
  expert::set_command(label, command, limit_);
  last_ = label.normalized;
  return {last_, rate};
}

}  // namespace seegrasp::eval
