#include "seegrasp/sim/physics_config.hpp"

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::sim {

void HandConfig::validate() const {
  constexpr const char* where = "HandConfig";
  check::positive(where, "max_speed", max_speed);
  check::positive(where, "max_force", max_force);
  check::positive(where, "move_force", move_force);
  check::positive(where, "move_time_constant", move_time_constant);
  check::positive(where, "stall_speed", stall_speed);
  if (stall_steps < 1) check::fail(where, "stall_steps", stall_steps, "an integer >= 1");
  check::non_negative(where, "epsilon_inner", epsilon_inner);
  check::non_negative(where, "epsilon_outer", epsilon_outer);
}

void ContactConfig::validate() const {
  constexpr const char* where = "ContactConfig";
  check::positive(where, "pad_friction", pad_friction);
  check::non_negative(where, "pad_spinning_friction", pad_spinning_friction);
  check::positive(where, "hand_friction", hand_friction);
  check::positive(where, "table_friction", table_friction);
  check::positive(where, "collision_margin", collision_margin);
}

void ObjectMaterial::validate() const {
  constexpr const char* where = "ObjectMaterial";
  check::positive(where, "mass", mass);
  check::positive(where, "friction", friction);
  check::non_negative(where, "rolling_friction", rolling_friction);
  check::non_negative(where, "spinning_friction", spinning_friction);
}

void SupportConfig::validate() const {
  constexpr const char* where = "SupportConfig";
  check::positive(where, "pedestal_radius", pedestal_radius);
  check::positive(where, "plate_side", plate_side);
  check::positive(where, "plate_thickness", plate_thickness);
}

}  // namespace seegrasp::sim
