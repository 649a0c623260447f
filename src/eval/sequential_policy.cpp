#include "seegrasp/eval/sequential_policy.hpp"

#include "seegrasp/core/error.hpp"

namespace seegrasp::eval {

SequentialPolicy::SequentialPolicy(std::unique_ptr<control::Policy> inner)
    : inner_(std::move(inner)) {
  if (!inner_) throw ConfigError("SequentialPolicy: inner policy is null: expected a policy");
}

std::array<float, 4> SequentialPolicy::predict(const cv::Mat& current) {
  last_ = inner_->predict(current);
  // The raw value that de-normalises to the width fraction 1 (fully open).
  const nn::LabelNormalization n = inner_->label_normalization();
  last_[3] = static_cast<float>((1.0 - n.action_min[3]) / (n.action_max[3] - n.action_min[3]));
  return last_;
}

}  // namespace seegrasp::eval
