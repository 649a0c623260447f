#include "seegrasp/nn/model.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/core/untrusted_text.hpp"
#include "seegrasp/core/warning.hpp"
#include "seegrasp/nn/safetensors.hpp"

namespace seegrasp::nn {
namespace {

// The marker of a file written by save_model(); its value is the metadata layout's version.
// Not "format": safetensors.torch writes {"format": "pt"} into plain PyTorch files.
constexpr const char* kFormatKey = "seegrasp_format";
constexpr const char* kFormatVersion = "1";

const std::set<std::string>& owned_keys() {
  static const std::set<std::string> keys = {
      kFormatKey,          "input_size",  "pixel_format",   "width_multiplier",
      "head_hidden",       "dropout",     "input_mean",     "input_std",
      "action_min",        "action_max",  "gripper_max_width", "width_label",
      "object_width",      "camera_fov_deg", "target_radius_fraction",
      "target_reference_fov_deg", "bracket_reach", "size_classes", "size_range",
      "outputs",           "yaw_rate_limit", "iconic_shape", "min_elongation"};
  return keys;
}

// The network's output set (metadata "outputs").
constexpr const char* kOutputNames4 = "vx,vy,vz,width";
constexpr const char* kOutputNames5 = "vx,vy,vz,width,yaw_rate";

// The setup's keys: all of them or none (a file written before the setup was recorded).
constexpr const char* kSetupKeys[] = {"gripper_max_width", "width_label", "object_width",
                                      "camera_fov_deg", "target_radius_fraction"};

std::string number(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

template <typename T>
std::string number_list(const T* values, std::size_t n, int digits) {
  std::string out = "[";
  for (std::size_t i = 0; i < n; ++i) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.*g", digits, static_cast<double>(values[i]));
    if (i) out += ",";
    out += buffer;
  }
  return out + "]";
}

[[noreturn]] void bad_metadata(const std::filesystem::path& path, std::string_view key,
                               std::string_view value, std::string_view expected) {
  throw FormatError(path.string() + ": metadata " + std::string(key) + " = " +
                    quoted_for_message(value) + ": expected " + std::string(expected));
}

const std::string& required(const std::map<std::string, std::string>& meta,
                            const std::filesystem::path& path, const std::string& key) {
  const auto it = meta.find(key);
  if (it == meta.end()) {
    throw FormatError(path.string() + ": metadata key " + key + " missing (required when " +
                      kFormatKey + " is present)");
  }
  return it->second;
}

double parse_double(const std::filesystem::path& path, const std::string& key,
                    const std::string& text) {
  try {
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size() && std::isfinite(value)) return value;
  } catch (const std::exception&) {
  }
  bad_metadata(path, key, text, "a finite number");
}

std::vector<double> parse_list(const std::filesystem::path& path, const std::string& key,
                               const std::string& text, std::size_t count_min,
                               std::size_t count_max) {
  check_json_nesting(text, path.string() + ": metadata " + key);
  const auto json = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  const std::string expected = count_min == count_max
                                   ? "a JSON list of " + std::to_string(count_min) + " numbers"
                                   : "a JSON list of " + std::to_string(count_min) + " to " +
                                         std::to_string(count_max) + " numbers";
  if (!json.is_array() || json.size() < count_min || json.size() > count_max) {
    bad_metadata(path, key, text, expected);
  }
  std::vector<double> values;
  for (const auto& v : json) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) bad_metadata(path, key, text, expected);
    values.push_back(v.get<double>());
  }
  return values;
}

Architecture architecture_from_metadata(const std::map<std::string, std::string>& meta,
                                        const std::filesystem::path& path) {
  Architecture a;
  const std::string& version = required(meta, path, kFormatKey);
  if (version != kFormatVersion) {
    bad_metadata(path, kFormatKey, version, std::string("\"") + kFormatVersion + "\"");
  }
  const double size = parse_double(path, "input_size", required(meta, path, "input_size"));
  if (size != std::floor(size) || size < 0 || size > kMaxInputSize) {
    bad_metadata(path, "input_size", meta.at("input_size"), "an integer side in pixels");
  }
  a.input_size = static_cast<int>(size);
  const std::string& format = required(meta, path, "pixel_format");
  if (format != "gray" && format != "rgb")
    bad_metadata(path, "pixel_format", format, "gray or rgb");
  a.pixel_format = format == "gray" ? PixelFormat::Gray : PixelFormat::Rgb;
  a.width_multiplier =
      parse_double(path, "width_multiplier", required(meta, path, "width_multiplier"));
  a.head_hidden.clear();
  for (const double h :
       parse_list(path, "head_hidden", required(meta, path, "head_hidden"), 0, 16)) {
    if (h != std::floor(h) || h < 1 || h > 65536) {
      bad_metadata(path, "head_hidden", meta.at("head_hidden"), "integer widths in [1, 65536]");
    }
    a.head_hidden.push_back(static_cast<int>(h));
  }
  a.dropout = parse_double(path, "dropout", required(meta, path, "dropout"));
  // Optional: absent in files written before the yaw output (4 outputs).
  if (const auto it = meta.find("outputs"); it != meta.end()) {
    if (it->second == kOutputNames5) {
      a.yaw_output = true;
    } else if (it->second != kOutputNames4) {
      bad_metadata(path, "outputs", it->second,
                   std::string("\"") + kOutputNames4 + "\" or \"" + kOutputNames5 + "\"");
    }
  }
  try {
    a.validate();
  } catch (const ConfigError& e) {
    throw FormatError(path.string() + ": metadata describes an invalid network: " + e.what());
  }
  return a;
}

std::optional<ModelSetup> setup_from_metadata(const std::map<std::string, std::string>& meta,
                                              const std::filesystem::path& path) {
  int present = 0;
  for (const char* key : kSetupKeys) present += meta.count(key) ? 1 : 0;
  if (present == 0) {
    if (meta.count("target_reference_fov_deg")) {
      throw FormatError(path.string() + ": metadata key target_reference_fov_deg without the setup "
                        "(gripper_max_width, width_label, object_width, camera_fov_deg, "
                        "target_radius_fraction)");
    }
    return std::nullopt;
  }
  for (const char* key : kSetupKeys) {
    if (!meta.count(key)) {
      throw FormatError(path.string() + ": metadata key " + key +
                        " missing (the setup keys gripper_max_width, width_label, object_width, "
                        "camera_fov_deg, target_radius_fraction come together)");
    }
  }
  ModelSetup s;
  s.gripper_max_width =
      parse_double(path, "gripper_max_width", meta.at("gripper_max_width"));
  try {
    s.width_label = parse_width_label(meta.at("width_label"), "width_label");
    s.object_width = parse_object_width(meta.at("object_width"), "object_width");
  } catch (const ConfigError& e) {
    throw FormatError(path.string() + ": metadata " + e.what());
  }
  const auto fov = parse_list(path, "camera_fov_deg", meta.at("camera_fov_deg"), 2, 2);
  s.camera_fov_deg_min = fov[0];
  s.camera_fov_deg_max = fov[1];
  s.target_radius_fraction =
      parse_double(path, "target_radius_fraction", meta.at("target_radius_fraction"));
  // Optional: absent in files written before per-camera targets existed (a fixed target).
  if (const auto it = meta.find("target_reference_fov_deg"); it != meta.end()) {
    s.target_reference_fov_deg = parse_double(path, "target_reference_fov_deg", it->second);
  }
  // Optional: absent in files written before the bracket (a per-object mount); together.
  const int mount = static_cast<int>(meta.count("bracket_reach") + meta.count("size_classes") +
                                     meta.count("size_range"));
  if (mount != 0 && mount != 3) {
    throw FormatError(path.string() +
                      ": metadata keys bracket_reach, size_classes and size_range come together");
  }
  if (mount == 3) {
    s.bracket_reach = parse_double(path, "bracket_reach", meta.at("bracket_reach"));
    const double classes = parse_double(path, "size_classes", meta.at("size_classes"));
    if (!(classes >= 1 && classes <= 1000 && classes == std::floor(classes))) {
      bad_metadata(path, "size_classes", meta.at("size_classes"), "a whole number in [1, 1000]");
    }
    s.size_classes = static_cast<int>(classes);
    const auto range = parse_list(path, "size_range", meta.at("size_range"), 2, 2);
    s.size_min = range[0];
    s.size_max = range[1];
  }
  // Optional: absent in files written before the ellipse (the disc).
  if (const auto it = meta.find("iconic_shape"); it != meta.end()) {
    try {
      s.iconic_shape = vision::parse_iconic_shape(it->second, "iconic_shape");
    } catch (const ConfigError& e) {
      throw FormatError(path.string() + ": metadata " + e.what());
    }
    if (const auto e = meta.find("min_elongation"); e != meta.end()) {
      s.min_elongation = parse_double(path, "min_elongation", e->second);
    }
  }
  try {
    s.validate();
  } catch (const ConfigError& e) {
    throw FormatError(path.string() + ": metadata describes an invalid setup: " + e.what());
  }
  return s;
}

// A PyTorch-written file: the architecture follows from the tensor shapes.
Architecture architecture_from_shapes(const safetensors::Header& header,
                                      const std::filesystem::path& path, int input_size) {
  const auto* first = header.find("features.0.weight");
  if (first == nullptr) {
    throw FormatError(path.string() +
                      ": tensor features.0.weight missing (not a seegrasp or "
                      "torchvision AlexNet model)");
  }
  const auto& s = first->shape;
  if (s.size() != 4 || (s[1] != 1 && s[1] != 3) || s[2] != 11 || s[3] != 11 || s[0] < 1 ||
      s[0] > 4 * 64) {
    throw FormatError(path.string() + ": tensor features.0.weight has shape " +
                      shape_string(std::vector<std::int64_t>(s.begin(), s.end())) +
                      ", expected [c1,1,11,11] or [c1,3,11,11] (AlexNet's first convolution)");
  }
  Architecture a;
  a.input_size = input_size;
  a.pixel_format = s[1] == 1 ? PixelFormat::Gray : PixelFormat::Rgb;
  a.width_multiplier = static_cast<double>(s[0]) / kAlexNetChannels[0];
  a.dropout = 0.0;
  a.head_hidden.clear();
  int layers = 0;
  while (header.find("head." + std::to_string(layers) + ".weight") != nullptr) ++layers;
  if (layers == 0) throw FormatError(path.string() + ": tensor head.0.weight missing");
  {
    // A PyTorch model with the yaw output ends in 5 rows.
    const auto& last = header.find("head." + std::to_string(layers - 1) + ".weight")->shape;
    a.yaw_output = last.size() == 2 && last[0] == kOutputs + 1;
  }
  for (int l = 0; l + 1 < layers; ++l) {
    const auto& shape = header.find("head." + std::to_string(l) + ".weight")->shape;
    if (shape.size() != 2 || shape[0] < 1 || shape[0] > 65536) {
      throw FormatError(path.string() + ": tensor head." + std::to_string(l) +
                        ".weight has shape " +
                        shape_string(std::vector<std::int64_t>(shape.begin(), shape.end())) +
                        ", expected [out,in] with out in [1, 65536]");
    }
    a.head_hidden.push_back(static_cast<int>(shape[0]));
  }
  try {
    a.validate();
  } catch (const ConfigError& e) {
    throw FormatError(path.string() + ": the tensor shapes give an invalid network: " + e.what());
  }
  return a;
}

void check_finite(const Tensor& t, const std::filesystem::path& path) {
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t.values[i])) {
      throw FormatError(path.string() + ": tensor " + t.name + " has a non-finite value (" +
                        (std::isnan(t.values[i]) ? "NaN" : "Inf") + ") at element " +
                        std::to_string(i));
    }
  }
}

}  // namespace

Model Model::random(const Architecture& architecture, std::uint64_t seed) {
  Model model;
  model.architecture = architecture;
  model.weights = Parameters(architecture);
  auto tensors = model.weights.tensors();
  for (std::size_t i = 0; i < tensors.size(); i += 2) {
    // PyTorch's reset_parameters(): kaiming_uniform(a = sqrt(5)) on the weight is uniform in
    // +-1/sqrt(fan_in), and so is the bias.
    const auto& shape = tensors[i].shape;
    std::int64_t fan_in = 1;
    for (std::size_t d = 1; d < shape.size(); ++d) fan_in *= shape[d];
    const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in));
    for (std::size_t j = i; j < i + 2; ++j) {
      Rng rng = Rng::for_item(seed, j);
      for (auto& v : tensors[j].values) v = static_cast<float>(rng.uniform(-bound, bound));
    }
  }
  return model;
}

void Model::validate() const {
  architecture.validate();
  input_normalization.validate();
  if (label_normalization) label_normalization->validate();
  if (label_normalization && label_normalization->has_yaw() != architecture.yaw_output) {
    throw ConfigError(std::string("model: architecture.yaw_output is ") +
                      (architecture.yaw_output ? "true" : "false") +
                      " but label_normalization.yaw_rate_limit is " +
                      std::to_string(label_normalization->yaw_rate_limit) +
                      ": expected a limit > 0 exactly when the network has a yaw output");
  }
  if (setup) setup->validate();
  if (!weights.matches(architecture)) {
    throw ConfigError("model: the weights' tensors do not match the architecture");
  }
  for (const auto& t : weights.tensors()) check_finite(t, "model");
  for (const auto& [key, value] : extra_metadata) {
    if (owned_keys().count(key)) {
      throw ConfigError("model.extra_metadata[\"" + key +
                        "\"]: the key belongs to the model "
                        "format; set the field instead");
    }
  }
}

std::map<std::string, std::string> model_metadata(const Model& model) {
  std::map<std::string, std::string> meta = model.extra_metadata;
  const Architecture& a = model.architecture;
  meta[kFormatKey] = kFormatVersion;
  meta["input_size"] = std::to_string(a.input_size);
  meta["pixel_format"] = std::string(pixel_format_name(a.pixel_format));
  meta["width_multiplier"] = number(a.width_multiplier);
  meta["head_hidden"] = number_list(a.head_hidden.data(), a.head_hidden.size(), 10);
  meta["dropout"] = number(a.dropout);
  meta["outputs"] = a.yaw_output ? kOutputNames5 : kOutputNames4;
  const std::size_t channels = a.input_channels();
  meta["input_mean"] = number_list(model.input_normalization.mean.data(), channels, 9);
  meta["input_std"] = number_list(model.input_normalization.std.data(), channels, 9);
  if (model.label_normalization) {
    meta["action_min"] = number_list(model.label_normalization->action_min.data(), 4, 17);
    meta["action_max"] = number_list(model.label_normalization->action_max.data(), 4, 17);
    if (model.label_normalization->has_yaw()) {
      meta["yaw_rate_limit"] = number(model.label_normalization->yaw_rate_limit);
    }
  }
  if (model.setup) {
    const ModelSetup& s = *model.setup;
    meta["gripper_max_width"] = number(s.gripper_max_width);
    meta["width_label"] = std::string(width_label_name(s.width_label));
    meta["object_width"] = std::string(object_width_name(s.object_width));
    const double fov[2] = {s.camera_fov_deg_min, s.camera_fov_deg_max};
    meta["camera_fov_deg"] = number_list(fov, 2, 17);
    meta["target_radius_fraction"] = number(s.target_radius_fraction);
    if (s.per_camera_target()) meta["target_reference_fov_deg"] = number(s.target_reference_fov_deg);
    if (s.bracket()) {
      meta["bracket_reach"] = number(s.bracket_reach);
      meta["size_classes"] = std::to_string(s.size_classes);
      const double range[2] = {s.size_min, s.size_max};
      meta["size_range"] = number_list(range, 2, 17);
    }
    if (s.iconic_shape != vision::IconicShape::Disc) {
      meta["iconic_shape"] = vision::iconic_shape_name(s.iconic_shape);
      meta["min_elongation"] = number(s.min_elongation);
    }
  }
  return meta;
}

void save_model(const Model& model, const std::filesystem::path& path) {
  model.validate();
  std::vector<safetensors::TensorToWrite> tensors;
  for (const auto& t : model.weights.tensors()) {
    tensors.push_back({t.name, std::vector<std::uint64_t>(t.shape.begin(), t.shape.end()), t.span(),
                       safetensors::DType::F32});
  }
  safetensors::write(path, tensors, model_metadata(model));
}

namespace {

// The architecture decides what is allocated (4 bytes a parameter): a small file whose metadata
// claims a huge network is refused here, before that allocation, if its tensor data could not
// hold the parameters even in the smallest dtype read (2 bytes, F16/BF16). So loading never
// allocates more than twice the file's size for the weights.
void check_the_file_can_hold(const Architecture& a, const safetensors::Header& header,
                             const std::filesystem::path& path, const std::string& reason) {
  std::uint64_t data_bytes = 0;
  for (const auto& info : header.tensors) data_bytes += info.end - info.begin;
  const auto parameters = static_cast<std::uint64_t>(a.parameter_count());
  if (parameters > data_bytes / 2) {
    throw FormatError(path.string() + ": " + std::to_string(parameters) + " parameters " + reason +
                      " need at least " + std::to_string(2 * parameters) +
                      " bytes of tensor data, but the file holds " + std::to_string(data_bytes));
  }
}

// Every tensor the architecture has, in its shape, finite; none besides.
Parameters read_weights(const Architecture& a, const safetensors::Reader& reader,
                        const std::filesystem::path& path, const std::string& reason) {
  const auto& header = reader.header();
  Parameters weights(a);
  std::set<std::string> expected;
  for (auto& t : weights.tensors()) {
    expected.insert(t.name);
    const auto* info = header.find(t.name);
    if (info == nullptr) throw FormatError(path.string() + ": tensor " + t.name + " missing");
    const std::vector<std::int64_t> shape(info->shape.begin(), info->shape.end());
    if (shape != t.shape) {
      throw FormatError(path.string() + ": tensor " + t.name + " has shape " + shape_string(shape) +
                        ", expected " + t.shape_string() + " " + reason);
    }
    reader.read_f32(*info, t.span());
    check_finite(t, path);
  }
  for (const auto& info : header.tensors) {
    if (!expected.count(info.name)) {
      throw FormatError(path.string() + ": unexpected tensor " + quoted_for_message(info.name, 120) +
                        " (a " + std::to_string(a.head_layers()) + "-layer head has head.0 to head." +
                        std::to_string(a.head_layers() - 1) + ")");
    }
  }
  return weights;
}

void read_input_normalization(const std::map<std::string, std::string>& meta,
                              const std::filesystem::path& path, std::size_t channels,
                              InputNormalization& normalization) {
  if (!meta.count("input_mean") && !meta.count("input_std")) return;
  const auto mean =
      parse_list(path, "input_mean", required(meta, path, "input_mean"), channels, channels);
  const auto std =
      parse_list(path, "input_std", required(meta, path, "input_std"), channels, channels);
  for (std::size_t c = 0; c < channels; ++c) {
    if (!(std[c] > 0)) bad_metadata(path, "input_std", meta.at("input_std"), "values > 0");
    normalization.mean[c] = static_cast<float>(mean[c]);
    normalization.std[c] = static_cast<float>(std[c]);
  }
}

std::optional<LabelNormalization> read_label_normalization(
    const std::map<std::string, std::string>& meta, const std::filesystem::path& path) {
  if (!meta.count("action_min") && !meta.count("action_max")) return std::nullopt;
  const auto lo = parse_list(path, "action_min", required(meta, path, "action_min"), 4, 4);
  const auto hi = parse_list(path, "action_max", required(meta, path, "action_max"), 4, 4);
  LabelNormalization labels;
  for (int i = 0; i < 4; ++i) {
    labels.action_min[i] = lo[i];
    labels.action_max[i] = hi[i];
    if (!(hi[i] > lo[i])) {
      bad_metadata(path, "action_max", meta.at("action_max"),
                   "every action_max[i] > action_min[i]");
    }
  }
  // Bounds a controller could mean: a file claiming 1e308 m/s would have every command clipped
  // by the safety limits at best.
  for (int i = 0; i < 4; ++i) {
    const double limit = i < 3 ? LabelNormalization::kMaxSpeed : LabelNormalization::kMaxWidth;
    const char* key = std::fabs(labels.action_min[i]) > limit ? "action_min" : "action_max";
    if (std::fabs(labels.action_min[i]) > limit || std::fabs(labels.action_max[i]) > limit) {
      bad_metadata(path, key, meta.at(key),
                   i < 3 ? "velocity bounds within +-10 m/s" : "width bounds within +-1");
    }
  }
  if (const auto it = meta.find("yaw_rate_limit"); it != meta.end()) {
    labels.yaw_rate_limit = parse_double(path, "yaw_rate_limit", it->second);
    if (!(labels.yaw_rate_limit > 0.0 && labels.yaw_rate_limit <= LabelNormalization::kMaxYawRate)) {
      bad_metadata(path, "yaw_rate_limit", it->second, "a rate in (0, 10] rad/s");
    }
  }
  return labels;
}

}  // namespace

Model load_model(const std::filesystem::path& path, const LoadOptions& options) {
  const auto reader = safetensors::Reader::open(path);
  const auto& header = reader.header();
  const auto& meta = reader.metadata();
  const bool ours = meta.count(kFormatKey) != 0;
  if (!reader.has_checksums()) {
    warn(path.string() + ": no tensor checksums (written by an older seegrasp or another tool): "
                         "read as it is, but a changed weight cannot be detected");
  }

  Model model;
  model.architecture = ours ? architecture_from_metadata(meta, path)
                            : architecture_from_shapes(header, path, options.input_size);
  const Architecture& a = model.architecture;
  const std::string reason = ours ? "for the architecture in its metadata"
                                  : "for a " + std::to_string(a.input_channels()) +
                                        "-channel model of width x" + number(a.width_multiplier) +
                                        " (from features.0.weight)";
  check_the_file_can_hold(a, header, path, reason);
  model.weights = read_weights(a, reader, path, reason);
  if (!ours) {
    model.extra_metadata = meta;
    return model;
  }
  read_input_normalization(meta, path, a.input_channels(), model.input_normalization);
  model.label_normalization = read_label_normalization(meta, path);
  if (model.label_normalization && model.label_normalization->has_yaw() != a.yaw_output) {
    throw FormatError(path.string() + ": metadata outputs = " +
                      quoted_for_message(meta.count("outputs") ? meta.at("outputs") : "(absent)") +
                      (a.yaw_output ? " without yaw_rate_limit" : " with yaw_rate_limit") +
                      ": expected yaw_rate_limit exactly when the outputs include yaw_rate");
  }
  model.setup = setup_from_metadata(meta, path);
  for (const auto& [key, value] : meta) {
    if (!owned_keys().count(key)) model.extra_metadata[key] = value;
  }
  return model;
}

}  // namespace seegrasp::nn
