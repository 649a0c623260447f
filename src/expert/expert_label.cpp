#include "seegrasp/expert/expert_label.hpp"

#include <algorithm>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::expert {

ExpertLabel expert_label(const ExpertFieldConfig& field, double velocity_limit,
                         const LabelState& state, bool feed_forward) {
  check::positive("expert_label", "velocity_limit", velocity_limit);
  if (!state.camera_v_object.allFinite()) {
    throw ConfigError("expert_label: camera_v_object is not finite: expected m/s");
  }
  const ExpertCommand command = expert_command(field, state.camera_p_goal, state.object_radius, state.top);
  ExpertLabel label;
  Eigen::Vector3d v = command.velocity;
  if (feed_forward) v += state.camera_v_object;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(v[i]) > velocity_limit) ++label.clipped;
  }
  set_command(label, ExpertCommand{v, command.width_fraction}, velocity_limit);
  return label;
}

void set_command(ExpertLabel& label, const ExpertCommand& command, double velocity_limit) {
  for (int i = 0; i < 3; ++i) {
    label.velocity[i] = std::clamp(command.velocity[i], -velocity_limit, velocity_limit);
    label.normalized[static_cast<std::size_t>(i)] = std::clamp(
        static_cast<float>((label.velocity[i] + velocity_limit) / (2.0 * velocity_limit)), 0.0f,
        1.0f);
  }
  label.width_fraction = std::clamp(command.width_fraction, 0.0, 1.0);
  label.normalized[3] = static_cast<float>(label.width_fraction);
}

}  // namespace seegrasp::expert
