#include "seegrasp/eval/sequential_policy.hpp"

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::eval {

SequentialPolicy::SequentialPolicy(std::unique_ptr<control::Policy> inner, double open_fraction)
    : inner_(std::move(inner)), open_fraction_(open_fraction) {
  if (!inner_) throw ConfigError("SequentialPolicy: inner policy is null: expected a policy");
  check::in_range("SequentialPolicy", "open_fraction", open_fraction, 0.0, 1.0);
}

std::array<float, 4> SequentialPolicy::predict(const cv::Mat& current) {
  last_ = inner_->predict(current);
  // The raw value that de-normalises to the held width fraction.
  const nn::LabelNormalization n = inner_->label_normalization();
  last_[3] = static_cast<float>((open_fraction_ - n.action_min[3]) /
                                (n.action_max[3] - n.action_min[3]));
  return last_;
}

}  // namespace seegrasp::eval
