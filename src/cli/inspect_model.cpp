// `seegrasp inspect MODEL.safetensors`: loads the model with every check the library applies and
// prints what a user needs to know before using it.
#include <iostream>
#include <nlohmann/json.hpp>

#include "inspect.hpp"
#include "seegrasp/core/untrusted_text.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::cli {

void inspect_model(const InspectOptions& options) {
  const nn::Model model = nn::load_model(options.file);
  const nn::Architecture& a = model.architecture;
  nlohmann::json summary;
  summary["file"] = options.file.string();
  summary["input_size"] = a.input_size;  // 0: not recorded (a PyTorch-written file)
  summary["pixel_format"] = std::string(nn::pixel_format_name(a.pixel_format));
  summary["width_multiplier"] = a.width_multiplier;
  summary["branch_channels"] = a.branch_channels();
  std::vector<int> head;
  for (int l = 0; l < a.head_layers(); ++l) head.push_back(a.head_in(l));
  head.push_back(a.outputs());
  summary["head"] = head;
  summary["dropout"] = a.dropout;
  summary["outputs"] = a.yaw_output ? std::vector<std::string>{"vx", "vy", "vz", "width", "yaw_rate"}
                                    : std::vector<std::string>{"vx", "vy", "vz", "width"};
  summary["parameters"] = a.parameter_count();
  const std::size_t channels = a.input_channels();
  const std::vector<float> mean(model.input_normalization.mean.begin(),
                                model.input_normalization.mean.begin() + channels);
  const std::vector<float> std(model.input_normalization.std.begin(),
                               model.input_normalization.std.begin() + channels);
  summary["input_mean"] = mean;
  summary["input_std"] = std;
  if (model.label_normalization) {
    summary["action_min"] = model.label_normalization->action_min;
    summary["action_max"] = model.label_normalization->action_max;
    summary["yaw_rate_limit"] = model.label_normalization->yaw_rate_limit;  // 0: no yaw output
  }
  if (model.setup) {
    const nn::ModelSetup& s = *model.setup;
    summary["setup"] = {{"gripper_max_width_m", s.gripper_max_width},
                        {"width_label", std::string(nn::width_label_name(s.width_label))},
                        {"object_width", std::string(nn::object_width_name(s.object_width))},
                        {"camera_fov_deg", {s.camera_fov_deg_min, s.camera_fov_deg_max}},
                        {"target_radius_fraction", s.target_radius_fraction}};
  } else {
    summary["setup"] = nullptr;  // not recorded (an older file, or PyTorch-written)
  }
  summary["metadata"] = nn::model_metadata(model);
  if (!options.json.empty() && write_inspect_json(options, summary.dump(2) + "\n")) return;
  std::cout << options.file.string() << ": Siamese AlexNet, " << a.parameter_count()
            << " parameters\n";
  std::cout << "  input        "
            << (a.input_size ? std::to_string(a.input_size) + "x" + std::to_string(a.input_size)
                             : std::string("size not recorded (any side >= 63)"))
            << ", " << nn::pixel_format_name(a.pixel_format) << "\n";
  std::cout << "  branch       width x" << a.width_multiplier << ", channels "
            << nlohmann::json(a.branch_channels()).dump() << "\n";
  std::cout << "  head         " << nlohmann::json(head).dump() << ", dropout " << a.dropout
            << "\n";
  std::cout << "  input norm   mean " << nlohmann::json(mean).dump() << ", std "
            << nlohmann::json(std).dump() << " (x = (v / 255 - mean) / std)\n";
  if (model.label_normalization) {
    std::cout << "  labels       action_min "
              << nlohmann::json(model.label_normalization->action_min).dump() << ", action_max "
              << nlohmann::json(model.label_normalization->action_max).dump()
              << " ([vx, vy, vz] m/s camera frame, width)\n";
    if (model.label_normalization->has_yaw()) {
      std::cout << "  yaw output   +-" << model.label_normalization->yaw_rate_limit
                << " rad/s about the optical axis\n";
    }
  } else {
    std::cout << "  labels       no label normalisation recorded (raw outputs only)\n";
  }
  if (model.setup) {
    std::cout << "  setup        " << model.setup->to_string() << "\n";
  } else {
    std::cout << "  setup        not recorded (written before models carried it, or by "
                 "PyTorch): a controller assumes "
              << nn::ModelSetup{}.to_string() << " (docs/model_format.md)\n";
  }
  for (const auto& [key, value] : model.extra_metadata) {
    // Values from the file: cut and escaped, so a metadata string cannot write terminal codes.
    std::cout << "  metadata     " << shown_in_listing(key, 60) << " = " << shown_in_listing(value)
              << "\n";
  }
}

}  // namespace seegrasp::cli
