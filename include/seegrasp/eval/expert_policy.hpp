#pragma once
// The scripted expert as a control::Policy, so that it runs through exactly the chain the learned
// policy runs through (Controller: saturation, stop rule, jerk-limited limiter, width rate limit;
// then the 1 kHz CommandFilter): the expert's field (expert/expert_field.hpp) evaluated on the
// true displacement to the grasp pose. It is what the network imitates, so an upper bound on
// what the network can reach. Its outputs are encoded with the dataset's label normalisation
// (velocity_limit, width fraction) exactly as the labels are.
//
// The image is ignored (the policy reads a GroundTruth that the episode runner fills in for the
// frame being ticked), but the Controller still draws it, so "no detection" behaves as for the
// network (NoTarget, the policy is not called).
// Threading: one instance per Controller; the GroundTruth is written by the thread that ticks.
#include <Eigen/Core>
#include <array>
#include <string>

#include "seegrasp/control/policy.hpp"
#include "seegrasp/eval/records_output.hpp"
#include "seegrasp/expert/expert_field.hpp"
#include "seegrasp/expert/hand_turn.hpp"
#include "seegrasp/expert/top_clearance.hpp"

namespace seegrasp::eval {

// What the camera frame being ticked shows, from the simulator.
struct GroundTruth {
  // m, where the camera sits at its grasp pose ("goal"), in the current camera frame
  Eigen::Vector3d camera_p_goal = Eigen::Vector3d::Zero();
  double ball_radius = 0.04;  // m
  // m/s, the ball's velocity (its motion in the base frame) in the current camera axes
  Eigen::Vector3d camera_v_ball = Eigen::Vector3d::Zero();
  // rad, the object's grasp axis in the image from the fingers' closing direction
  // (sim::grasp_axis_angle); 0 for a round object, or when the hand is not to turn.
  double grasp_axis_angle = 0.0;
  // The hand kept open past a full-width top (expert/top_clearance.hpp), on the controller's
  // width scale; the default changes nothing (a round object).
  expert::TopClearance top_clearance{};
};

class ExpertPolicy final : public control::Policy, public RecordsOutput {
 public:
  // `truth` must outlive the policy. `velocity_limit`: m/s, the label range per component (the
  // generator clips labels there too). `feed_forward`: add the ball's velocity to the field's
  // (expert/expert_label.hpp); off, the expert the network imitates from the generator's data.
  // Throws ConfigError for a bad field or limit.
  ExpertPolicy(const vision::IconicConfig& input, const expert::ExpertFieldConfig& field,
               double velocity_limit, const GroundTruth* truth, bool feed_forward = false);

  vision::IconicConfig input() const override { return input_; }
  nn::LabelNormalization label_normalization() const override;
  void set_target(const cv::Mat&) override {}
  std::array<float, 4> predict(const cv::Mat& current) override;
  // predict() and, with turn_hand, the turning expert of expert/hand_turn.hpp on the truth's
  // grasp-axis angle (the rule the generator records with GeneratorConfig::turn_hand).
  control::PolicyOutput act(const cv::Mat& current) override;
  bool turn_hand = false;
  std::string describe() const override { return "expert"; }
  const std::array<float, 4>& last_output() const override { return last_; }

 private:
  vision::IconicConfig input_;
  expert::ExpertFieldConfig field_;
  double limit_;
  const GroundTruth* truth_;
  bool feed_forward_;
  std::array<float, 4> last_{};
};

}  // namespace seegrasp::eval
