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
  constexpr double kAligned = 0.1;       // rad
  constexpr double kTurnAbove = 0.04;    // m before the goal along the optical axis
  std::array<float, 4> raw = predict(current);
  if (!turn_hand) return {raw, 0.0};
  const double angle = truth_->grasp_axis_angle;
  if (std::abs(angle) > kAligned && truth_->camera_p_goal.z() < kTurnAbove) {
    const nn::LabelNormalization n = label_normalization();
    std::array<double, 4> physical = n.to_physical(raw);
    physical[2] = std::min(physical[2], 0.0);  // no nearer along the axis until lined up
    raw = n.to_normalized(physical);
  }
  // The closing schedule is keyed to the width across the grasp axis; until the fingers face
  // it the object is wider across them, so the hand stays open.
  if (std::abs(angle) > kAligned) raw[3] = 1.0f;
  last_ = raw;
  return {raw, expert_yaw_rate(angle)};
}

double expert_yaw_rate(double angle, double max_rate, double knee) {
  return max_rate * angle / std::sqrt(angle * angle + knee * knee);
}

}  // namespace seegrasp::eval
