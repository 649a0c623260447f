#include "seegrasp/eval/sequential_policy.hpp"

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::eval {

void ImageCloseTrigger::validate() const {
  check::positive("ImageCloseTrigger", "close_error", close_error);
  if (steady_ticks < 1) {
    check::fail("ImageCloseTrigger", "steady_ticks", steady_ticks, "an integer >= 1");
  }
}

SequentialPolicy::SequentialPolicy(std::unique_ptr<control::Policy> inner, double open_fraction)
    : inner_(std::move(inner)), open_fraction_(open_fraction) {
  if (!inner_) throw ConfigError("SequentialPolicy: inner policy is null: expected a policy");
  check::in_range("SequentialPolicy", "open_fraction", open_fraction, 0.0, 1.0);
}

SequentialPolicy::SequentialPolicy(std::unique_ptr<control::Policy> inner, double open_fraction,
                                   const ImageCloseTrigger& trigger, const DiscFeatures& features)
    : SequentialPolicy(std::move(inner), open_fraction) {
  trigger.validate();
  trigger_ = trigger;
  features_ = features;
}

std::array<float, 4> SequentialPolicy::predict(const cv::Mat& current) {
  last_ = inner_->predict(current);
  if (trigger_ && !closing_) {
    const std::optional<Eigen::Vector3d> s = features_->features(current);
    steady_ = s && features_->error(*s).norm() < trigger_->close_error ? steady_ + 1 : 0;
    closing_ = steady_ >= trigger_->steady_ticks;
  }
  // The raw value that de-normalises to the held width fraction (0 once the trigger fired).
  const nn::LabelNormalization n = inner_->label_normalization();
  const double fraction = closing_ ? 0.0 : open_fraction_;
  last_[3] = static_cast<float>((fraction - n.action_min[3]) / (n.action_max[3] - n.action_min[3]));
  return last_;
}

std::string SequentialPolicy::describe() const {
  std::string d = "sequential(" + inner_->describe();
  if (trigger_) {
    d += ", closes below feature error " + std::to_string(trigger_->close_error) + " for " +
         std::to_string(trigger_->steady_ticks) + " frames";
  }
  return d + ")";
}

}  // namespace seegrasp::eval
