#include "dataset_setup.hpp"

#include <nlohmann/json.hpp>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/untrusted_text.hpp"

namespace seegrasp::train::detail {
namespace {

using Json = nlohmann::json;

// The value at a dotted path ("world.camera.fov_deg"), or nullptr.
const Json* at_path(const Json& root, const std::string& path) {
  const Json* node = &root;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? dot : dot - start);
    if (!node->is_object()) return nullptr;
    const auto it = node->find(key);
    if (it == node->end()) return nullptr;
    node = &*it;
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return node;
}

double number_at(const Json& root, const std::string& path, const std::string& name) {
  const Json* v = at_path(root, path);
  if (v == nullptr) {
    throw FormatError(name + ": env_args has no " + path +
                      " (a dataset that records gripper_max_width_m records the camera FOV and "
                      "world.target.radius_fraction too, docs/dataset.md)");
  }
  if (!v->is_number()) {
    throw FormatError(name + ": env_args " + path + " = " + v->dump() + ": expected a number");
  }
  return v->get<double>();
}

}  // namespace

std::optional<nn::ModelSetup> setup_from_env_args(const std::string& env_args,
                                                  const std::string& name) {
  check_json_nesting(env_args, name + ": env_args");  // the Reader bounds it too
  const Json root = Json::parse(env_args, nullptr, /*allow_exceptions=*/false);
  if (!root.is_object()) return std::nullopt;
  const bool any = at_path(root, "gripper_max_width_m") || at_path(root, "fov_range_deg") ||
                   at_path(root, "world.camera.fov_deg") ||
                   at_path(root, "world.target.radius_fraction");
  if (!any) return std::nullopt;
  nn::ModelSetup s;
  s.gripper_max_width = number_at(root, "gripper_max_width_m", name);
  if (const Json* range = at_path(root, "fov_range_deg")) {
    if (!range->is_array() || range->size() != 2 || !(*range)[0].is_number() ||
        !(*range)[1].is_number()) {
      throw FormatError(name + ": env_args fov_range_deg = " + range->dump() +
                        ": expected [min, max] in degrees");
    }
    s.camera_fov_deg_min = (*range)[0].get<double>();
    s.camera_fov_deg_max = (*range)[1].get<double>();
  } else {
    s.camera_fov_deg_min = s.camera_fov_deg_max = number_at(root, "world.camera.fov_deg", name);
  }
  s.target_radius_fraction = number_at(root, "world.target.radius_fraction", name);
  if (const Json* per_camera = at_path(root, "per_camera_target")) {
    if (!per_camera->is_boolean()) {
      throw FormatError(name + ": env_args per_camera_target = " + per_camera->dump() +
                        ": expected true or false");
    }
    // The disc world.target.radius_fraction is the one seen through world.camera.fov_deg.
    if (per_camera->get<bool>()) {
      s.target_reference_fov_deg = number_at(root, "world.camera.fov_deg", name);
    }
  }
  if (at_path(root, "bracket_reach_m")) {
    s.bracket_reach = number_at(root, "bracket_reach_m", name);
    s.size_classes = static_cast<int>(number_at(root, "size_classes", name));
    s.size_min = number_at(root, "object.radius_min_m", name);
    s.size_max = number_at(root, "object.radius_max_m", name);
  }
  if (const Json* shape = at_path(root, "image.shape")) {
    if (!shape->is_string()) {
      throw FormatError(name + ": env_args image.shape = " + shape->dump() +
                        ": expected \"disc\" or \"ellipse\"");
    }
    try {
      s.iconic_shape = vision::parse_iconic_shape(shape->get<std::string>(), "env_args image.shape");
    } catch (const ConfigError& e) {
      throw FormatError(name + ": " + e.what());
    }
    s.min_elongation = number_at(root, "image.min_elongation", name);
  }
  try {
    s.validate();
  } catch (const ConfigError& e) {
    throw FormatError(name + ": env_args describes a setup no model can have: " + e.what());
  }
  return s;
}

}  // namespace seegrasp::train::detail
