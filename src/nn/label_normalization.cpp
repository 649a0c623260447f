#include "seegrasp/nn/label_normalization.hpp"

#include <cmath>
#include <string>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::nn {

void LabelNormalization::validate() const {
  for (int i = 0; i < 4; ++i) {
    const std::string index = "[" + std::to_string(i) + "]";
    check::finite("label_normalization", "action_min" + index, action_min[i]);
    check::finite("label_normalization", "action_max" + index, action_max[i]);
    const double limit = i < 3 ? kMaxSpeed : kMaxWidth;
    for (const auto& [name, v] : {std::pair{"action_min", action_min[i]}, {"action_max", action_max[i]}}) {
      if (std::fabs(v) > limit) {
        check::fail("label_normalization", name + index, v,
                    i < 3 ? "a velocity bound within +-10 m/s" : "a width bound within +-1");
      }
    }
    if (!(action_max[i] > action_min[i])) {
      check::fail("label_normalization", "action_max" + index, action_max[i],
                  "a bound > action_min" + index + " = " + std::to_string(action_min[i]));
    }
  }
  if (!(yaw_rate_limit == 0.0 || (yaw_rate_limit > 0.0 && yaw_rate_limit <= kMaxYawRate))) {
    check::fail("label_normalization", "yaw_rate_limit", yaw_rate_limit,
                "0 (no yaw output) or a rate in (0, 10] rad/s");
  }
}

std::array<double, 4> LabelNormalization::to_physical(const std::array<float, 4>& raw) const {
  std::array<double, 4> out{};
  for (int i = 0; i < 4; ++i) out[i] = action_min[i] + raw[i] * (action_max[i] - action_min[i]);
  return out;
}

std::array<float, 4> LabelNormalization::to_normalized(
    const std::array<double, 4>& physical) const {
  std::array<float, 4> out{};
  for (int i = 0; i < 4; ++i) {
    out[i] = static_cast<float>((physical[i] - action_min[i]) / (action_max[i] - action_min[i]));
  }
  return out;
}

}  // namespace seegrasp::nn
