#pragma once
// The "traditional method" of paper Fig. 11 as a control::Policy: any policy's velocity with the
// gripper held open (width fraction 1); the Controller closes it only once it has converged
// (approach first, then grasp). With the expert inside, the arm moves as the expert's does and
// only the gripper schedule differs, which isolates what the synergy changes.
// Threading: one instance per Controller.
#include <array>
#include <memory>
#include <string>

#include "seegrasp/control/policy.hpp"
#include "seegrasp/eval/records_output.hpp"

namespace seegrasp::eval {

class SequentialPolicy final : public control::Policy, public RecordsOutput {
 public:
  // Wraps `inner` (non-null; throws ConfigError otherwise).
  explicit SequentialPolicy(std::unique_ptr<control::Policy> inner);

  vision::IconicConfig input() const override { return inner_->input(); }
  nn::LabelNormalization label_normalization() const override {
    return inner_->label_normalization();
  }
  void set_target(const cv::Mat& target) override { inner_->set_target(target); }
  // The inner policy's velocity; the width output that means "fully open".
  std::array<float, 4> predict(const cv::Mat& current) override;
  std::string describe() const override { return "sequential(" + inner_->describe() + ")"; }
  const std::array<float, 4>& last_output() const override { return last_; }

 private:
  std::unique_ptr<control::Policy> inner_;
  std::array<float, 4> last_{};
};

}  // namespace seegrasp::eval
