#include "seegrasp/expert/hand_turn.hpp"

#include <algorithm>
#include <cmath>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/smoothstep.hpp"
#include "seegrasp/sim/grasp_axis.hpp"

namespace seegrasp::expert {

namespace {

constexpr double kHoldRamp = 0.02;  // m over which the hold comes in

}  // namespace

void HandTurnConfig::validate() const {
  constexpr const char* kWhere = "HandTurnConfig";
  check::positive(kWhere, "max_rate", max_rate);
  check::positive(kWhere, "knee", knee);
  check::positive(kWhere, "aligned", aligned);
  if (!(hold_within >= kHoldRamp)) check::fail(kWhere, "hold_within", hold_within, "m >= 0.02");
}

double expert_yaw_rate(double angle, const HandTurnConfig& config) {
  return config.max_rate * angle / std::sqrt(angle * angle + config.knee * config.knee);
}

bool turns_for(const sim::ObjectShape& object, double min_elongation) {
  if (!sim::has_grasp_axis(object)) return false;
  const Eigen::Vector3d& h = object.half_extents;
  const bool lying = object.kind == sim::ObjectShape::Kind::LyingCylinder;
  const double a = h.x(), b = lying ? h.z() : h.y();
  return std::max(a, b) >= min_elongation * std::min(a, b);
}

double apply_hand_turn(ExpertCommand& command, double angle, const Eigen::Vector3d& camera_p_goal,
                       const HandTurnConfig& config) {
  const double off = smoothstep(std::abs(angle), config.aligned, 2.0 * config.aligned);
  const double hold =
      smoothstep(camera_p_goal.z(), config.hold_within, config.hold_within - kHoldRamp);
  if (command.velocity.z() > 0.0) command.velocity.z() *= 1.0 - off * hold;
  const double n = std::clamp(command.width_fraction, 0.0, 1.0);
  command.width_fraction = n + off * (1.0 - n);
  return expert_yaw_rate(angle, config);
}

}  // namespace seegrasp::expert
