#include "seegrasp/dagger/mixture_policy.hpp"

#include <sstream>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::dagger {

namespace {

nn::ImageView view(const cv::Mat& m) {
  return nn::ImageView{m.data, m.rows, m.cols, m.channels(), static_cast<std::ptrdiff_t>(m.step)};
}

const nn::Model& checked(const std::shared_ptr<const nn::Model>& model) {
  if (!model) throw ConfigError("MixturePolicy: model is null: expected a loaded model");
  if (!model->label_normalization) {
    throw ConfigError(
        "MixturePolicy: the model has no label normalisation: expected a model "
        "written by seegrasp train");
  }
  if (model->architecture.input_size == 0) {
    throw ConfigError(
        "MixturePolicy: the model does not record its input size: expected a "
        "model written by seegrasp train");
  }
  return *model;
}

}  // namespace

void MixtureConfig::validate() const {
  check::in_range("MixtureConfig", "beta", beta, 0.0, 1.0);
  field.validate();
  check::positive("MixtureConfig", "velocity_limit", velocity_limit);
  hand_turn.validate();
}

MixturePolicy::MixturePolicy(std::shared_ptr<const nn::Model> model, const MixtureConfig& config,
                             const eval::GroundTruth* truth, Rng coin)
    : model_(std::move(model)),
      config_(config),
      truth_(truth),
      coin_(coin),
      session_(checked(model_), nn::InferenceOptions{.threads = 1}) {
  config_.validate();
  if (truth_ == nullptr) throw ConfigError("MixturePolicy: truth is null: expected a GroundTruth");
  // The model's own iconic image (a turning model's ellipse), as the Controller's network draws.
  input_ = control::iconic_input_of(*model_);
  normalization_ = *model_->label_normalization;
}

void MixturePolicy::set_target(const cv::Mat& target) { session_.set_target(view(target)); }

std::array<float, 4> MixturePolicy::predict(const cv::Mat& current) { return act(current).raw; }

control::PolicyOutput MixturePolicy::act(const cv::Mat& current) {
  current.copyTo(image_);
  last_.calls += 1;
  last_.truth = *truth_;
  last_.network = session_.predict(view(current));
  expert::ExpertLabel label =
      expert::expert_label(config_.field, config_.velocity_limit,
                           {.camera_p_goal = truth_->camera_p_goal,
                            .object_radius = truth_->ball_radius,
                            .camera_v_object = truth_->camera_v_ball,
                            .top = truth_->top_clearance.pass},
                           config_.feed_forward);
  last_.network_yaw_rate = 0.0;
  last_.label_yaw_rate = 0.0;
  // The rules the generator applies on top of the field: the turn (for a model with a yaw
  // output: the hand open and the approach held while off the axis) and the top clearance.
  expert::ExpertCommand command{label.velocity, label.width_fraction};
  if (turns_hand()) {
    last_.network_yaw_rate =
        normalization_.yaw_to_physical(session_.last_outputs()[nn::kYawOutput]);
    last_.label_yaw_rate = expert::apply_hand_turn(command, truth_->grasp_axis_angle,
                                                   truth_->camera_p_goal, config_.hand_turn);
  }
  expert::clear_top(command, truth_->camera_p_goal, truth_->top_clearance);
  expert::set_command(label, command, config_.velocity_limit);
  last_.label = label;
  // One coin per call whatever beta is, so the stream does not depend on it.
  last_.expert_acted = coin_.uniform() < config_.beta;
  if (!last_.expert_acted) return {last_.network, last_.network_yaw_rate};
  const expert::ExpertLabel& l = last_.label;
  return {normalization_.to_normalized(
              {l.velocity.x(), l.velocity.y(), l.velocity.z(), l.width_fraction}),
          last_.label_yaw_rate};
}

std::string MixturePolicy::describe() const {
  std::ostringstream out;
  out << "learner mixed with the expert (beta " << config_.beta << ")";
  return out.str();
}

}  // namespace seegrasp::dagger
