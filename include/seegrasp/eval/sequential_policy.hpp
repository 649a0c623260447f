#pragma once
// The "traditional method" of paper Fig. 11 as a control::Policy: any policy's velocity with the
// gripper held at a fixed opening; the Controller closes it only once it has converged (approach
// first, then grasp). With the expert inside, the arm moves as the expert's does and only the
// gripper schedule differs, which isolates what the synergy changes. The opening is the width
// fraction n = (w - w_s) / (w_max - w_s): 1 = fully open (the paper's baseline), or pre-shaped to
// the object's width plus a margin (what a practitioner does; EvalConfig::preshape_margin).
// With an ImageCloseTrigger it closes on a steady image instead (the tuned baseline,
// docs/evaluation.md).
// Threading: one instance per Controller.
#include <array>
#include <memory>
#include <optional>
#include <string>

#include "seegrasp/control/policy.hpp"
#include "seegrasp/eval/disc_features.hpp"
#include "seegrasp/eval/records_output.hpp"

namespace seegrasp::eval {

// Closing on the image instead of at convergence: once the disc's feature error |s - s*|
// (DiscFeatures, IBVS's) has stayed below close_error for steady_ticks frames in a row, the hand
// closes (width fraction 0, latched) while the arm may still move: a practitioner's "close when
// the image is steady", which also closes on an object that never lets the arm stop.
struct ImageCloseTrigger {
  double close_error = 0.05;  // > 0, normalised (0.05: ~5 mm across the view near the goal)
  int steady_ticks = 3;       // >= 1
  // Throws ConfigError naming the field.
  void validate() const;
};

class SequentialPolicy final : public control::Policy, public RecordsOutput {
 public:
  // Wraps `inner` (non-null) and holds the width fraction `open_fraction` (in [0, 1]) until the
  // Controller converges; throws ConfigError otherwise.
  explicit SequentialPolicy(std::unique_ptr<control::Policy> inner, double open_fraction = 1.0);
  // The same, closing on `trigger` measured with `features` (the camera's FOV and target).
  SequentialPolicy(std::unique_ptr<control::Policy> inner, double open_fraction,
                   const ImageCloseTrigger& trigger, const DiscFeatures& features);

  vision::IconicConfig input() const override { return inner_->input(); }
  nn::LabelNormalization label_normalization() const override {
    return inner_->label_normalization();
  }
  void set_target(const cv::Mat& target) override { inner_->set_target(target); }
  // The inner policy's velocity; the width output that means the held opening.
  std::array<float, 4> predict(const cv::Mat& current) override;
  std::string describe() const override;
  const std::array<float, 4>& last_output() const override { return last_; }

 private:
  std::unique_ptr<control::Policy> inner_;
  double open_fraction_;
  std::optional<ImageCloseTrigger> trigger_;
  std::optional<DiscFeatures> features_;
  int steady_ = 0;        // frames in a row inside close_error
  bool closing_ = false;  // the trigger fired
  std::array<float, 4> last_{};
};

}  // namespace seegrasp::eval
