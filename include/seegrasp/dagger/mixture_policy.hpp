#pragma once
// The policy a DAgger round rolls out: the learner mixed with the expert (Ross, Gordon & Bagnell
// 2011, pi_k = beta_k pi* + (1 - beta_k) pi_hat_k). Every tick it runs the network on the image
// the controller drew and computes the expert's label for the same frame from the runner's
// ground truth (expert/expert_label.hpp); then, with probability beta, the expert's command is
// what the controller executes, otherwise the network's. Both are kept for the recorder: the
// image with the expert's label becomes a training pair whoever acted, and the network's output
// says how wrong the learner was there.
//
// The mixture is per tick, one coin per call from the episode's own stream, so an episode depends
// on (model, beta, stream, episode) only. With beta = 0 it is the learner exactly (the same
// network, the same inference threads' result), with beta = 1 the expert of eval's ExpertPolicy
// (with the feed-forward option).
//
// A model with a yaw output turns the hand: the expert's label is then the turning expert's
// (expert/hand_turn.hpp, on the runner's grasp-axis angle, as eval's ExpertPolicy with
// turn_hand), its yaw rate labelled too, and the coin picks the network's or the expert's yaw with
// the rest of the command.
//
// Threading: one instance per Controller (one episode), used by the thread that ticks it.
// Allocation: predict() allocates nothing after its first call.
#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "seegrasp/control/policy.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/eval/expert_policy.hpp"
#include "seegrasp/expert/expert_label.hpp"
#include "seegrasp/expert/hand_turn.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::dagger {

struct MixtureConfig {
  double beta = 0.5;  // probability that the expert acts on a tick, in [0, 1]
  expert::ExpertFieldConfig field{};
  double velocity_limit = 0.5;  // m/s, the label range per component (the dataset's)
  bool feed_forward = true;     // the expert's label includes the object's velocity
  expert::HandTurnConfig hand_turn{};  // the turning expert, for a model with a yaw output
  // Throws ConfigError naming the field.
  void validate() const;
};

// What the latest predict() call saw and did.
struct MixtureCall {
  std::uint64_t calls = 0;         // predict() calls so far
  bool expert_acted = false;       // the controller got the expert's output this call
  std::array<float, 4> network{};  // the learner's raw output (the model's normalisation)
  expert::ExpertLabel label;       // the expert's label of this frame (dataset normalisation)
  eval::GroundTruth truth;         // the ground truth it was computed from
  // rad/s, for a model with a yaw output (0 otherwise): the learner's and the expert's yaw rate
  double network_yaw_rate = 0.0;
  double label_yaw_rate = 0.0;
};

class MixturePolicy final : public control::Policy {
 public:
  // `model` (with its label normalisation) is shared, read only; `truth` is the runner's for
  // the frame being ticked and must outlive the policy. Throws ConfigError for a bad config, a
  // model without label normalisation or input size, or a null truth.
  MixturePolicy(std::shared_ptr<const nn::Model> model, const MixtureConfig& config,
                const eval::GroundTruth* truth, Rng coin);

  vision::IconicConfig input() const override { return input_; }
  nn::LabelNormalization label_normalization() const override { return normalization_; }
  void set_target(const cv::Mat& target) override;
  std::array<float, 4> predict(const cv::Mat& current) override;
  // predict() and the yaw rate of whoever acted (0 for a model without a yaw output).
  control::PolicyOutput act(const cv::Mat& current) override;
  std::string describe() const override;
  bool turns_hand() const { return model_->architecture.yaw_output; }

  const MixtureCall& last_call() const { return last_; }
  // A copy of the image the latest call received (the network's input), CV_8UC(channels).
  const cv::Mat& last_image() const { return image_; }

 private:
  std::shared_ptr<const nn::Model> model_;
  MixtureConfig config_;
  const eval::GroundTruth* truth_;
  Rng coin_;
  vision::IconicConfig input_;
  nn::LabelNormalization normalization_;
  nn::InferenceSession session_;
  cv::Mat image_;
  MixtureCall last_;
};

}  // namespace seegrasp::dagger
