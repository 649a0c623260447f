#pragma once
// The "traditional method" of paper Fig. 11 as a control::Policy: any policy's velocity with the
// gripper held at a fixed opening; the Controller closes it only once it has converged (approach
// first, then grasp). With the expert inside, the arm moves as the expert's does and only the
// gripper schedule differs, which isolates what the synergy changes. The opening is the width
// fraction n = (w - w_s) / (w_max - w_s): 1 = fully open (the paper's baseline), or pre-shaped to
// the object's width plus a margin (what a practitioner does; EvalConfig::preshape_margin).
// Threading: one instance per Controller.
#include <array>
#include <memory>
#include <string>

#include "seegrasp/control/policy.hpp"
#include "seegrasp/eval/records_output.hpp"

namespace seegrasp::eval {

class SequentialPolicy final : public control::Policy, public RecordsOutput {
 public:
  // Wraps `inner` (non-null) and holds the width fraction `open_fraction` (in [0, 1]); throws
  // ConfigError otherwise.
  explicit SequentialPolicy(std::unique_ptr<control::Policy> inner, double open_fraction = 1.0);

  vision::IconicConfig input() const override { return inner_->input(); }
  nn::LabelNormalization label_normalization() const override {
    return inner_->label_normalization();
  }
  void set_target(const cv::Mat& target) override { inner_->set_target(target); }
  // The inner policy's velocity; the width output that means the held opening.
  std::array<float, 4> predict(const cv::Mat& current) override;
  std::string describe() const override { return "sequential(" + inner_->describe() + ")"; }
  const std::array<float, 4>& last_output() const override { return last_; }

 private:
  std::unique_ptr<control::Policy> inner_;
  double open_fraction_;
  std::array<float, 4> last_{};
};

}  // namespace seegrasp::eval
