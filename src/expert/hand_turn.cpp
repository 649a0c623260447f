#include "seegrasp/expert/hand_turn.hpp"

#include <algorithm>
#include <cmath>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::expert {

void HandTurnConfig::validate() const {
  constexpr const char* kWhere = "HandTurnConfig";
  check::positive(kWhere, "max_rate", max_rate);
  check::positive(kWhere, "knee", knee);
  check::non_negative(kWhere, "aligned", aligned);
  check::non_negative(kWhere, "hold_within", hold_within);
}

double expert_yaw_rate(double angle, const HandTurnConfig& config) {
  return config.max_rate * angle / std::sqrt(angle * angle + config.knee * config.knee);
}

double apply_hand_turn(ExpertCommand& command, double angle, const Eigen::Vector3d& camera_p_goal,
                       const HandTurnConfig& config) {
  if (std::abs(angle) > config.aligned) {
    if (camera_p_goal.z() < config.hold_within) {
      command.velocity.z() = std::min(command.velocity.z(), 0.0);
    }
    command.width_fraction = 1.0;
  }
  return expert_yaw_rate(angle, config);
}

}  // namespace seegrasp::expert
