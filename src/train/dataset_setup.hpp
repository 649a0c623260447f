#pragma once
// Internal to train: what a dataset says a model trained on it is for (nn::ModelSetup), read from
// its env_args, so that the trainer records it in the model file (docs/dataset.md, "What the
// trainer reads from env_args").
#include <optional>
#include <string>

#include "seegrasp/nn/model_setup.hpp"

namespace seegrasp::train::detail {

// From env_args (a JSON object): gripper_max_width_m (m), the camera FOV as fov_range_deg
// [min, max] or world.camera.fov_deg, and world.target.radius_fraction. The width label and
// the object width are the dataset format's own (docs/dataset.md): opening_fraction,
// extent_between_pads.
// nullopt when env_args is not a JSON object or has none of these keys (a dataset from another
// writer): the model then records no setup. Throws FormatError naming `name` and the key when
// only some are there or one is not a valid value.
std::optional<nn::ModelSetup> setup_from_env_args(const std::string& env_args,
                                                  const std::string& name);

}  // namespace seegrasp::train::detail
