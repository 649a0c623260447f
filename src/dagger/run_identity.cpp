// What a run starts from and what identifies it: the starting model and dataset, checked to
// belong together, and the run folder's config.json, which a resumed run must match.
#include <algorithm>
#include <sstream>

#include "dagger_run_impl.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/audit.hpp"

namespace seegrasp::dagger {

namespace fs = std::filesystem;
using detail::Json;
using detail::kMaxModelBytes;
using detail::kRunFormat;
using detail::read_json;

namespace {

// What identifies the starting dataset's contents without hashing its images: the generator's
// configuration, the demonstrations' sizes, every label and the split.
std::string dataset_fingerprint(const dataset::Reader& reader) {
  std::string bytes = reader.env_args();
  for (const dataset::DemoInfo& d : reader.demos()) {
    bytes.append(reinterpret_cast<const char*>(&d.num_samples), sizeof d.num_samples);
    const auto a = reader.actions(d.demo);
    bytes.append(reinterpret_cast<const char*>(a.data()), a.size_bytes());
  }
  for (std::uint32_t v : reader.split(dataset::kValidSplit)) {
    bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  return dataset::fnv1a64_hex(bytes);
}

}  // namespace

DaggerRun::Impl::Impl(DaggerConfig c, DaggerHooks h) : config(std::move(c)), hooks(std::move(h)) {
  config.validate();
  model_hash = dataset::fnv1a64_hex(read_file(config.model, kMaxModelBytes));
  const nn::Model model = nn::load_model(config.model);
  const dataset::Reader reader(config.dataset);
  dataset_hash = dataset_fingerprint(reader);
  dataset_digest = reader.content_digest();
  check_pair(model, reader, config.model.string());
  initial_demos = reader.demos().size();
  // Label the rollouts with the field the dataset's labels came from.
  config.episode.funnel_slope = funnel_slope_of(reader.env_args(), reader.name());
  // The aggregate renumbers demos in file order (aggregate_dataset.hpp).
  const auto& demos = reader.demos();
  for (std::uint32_t v : reader.split(dataset::kValidSplit)) {
    for (std::size_t i = 0; i < demos.size(); ++i) {
      if (demos[i].demo == v) initial_valid.push_back(static_cast<std::uint32_t>(i));
    }
  }
  std::sort(initial_valid.begin(), initial_valid.end());
  inspect_folder();
}

// The expert field's funnel recorded in env_args (field.funnel_slope); 0, the straight field,
// for a dataset made before the funnel existed.
double DaggerRun::Impl::funnel_slope_of(const std::string& env_args, const std::string& name) {
  const Json env = Json::parse(env_args, nullptr, false);
  if (!env.is_object()) return 0.0;
  const auto field = env.find("field");
  if (field == env.end() || !field->is_object()) return 0.0;
  const auto slope = field->find("funnel_slope");
  if (slope == field->end()) return 0.0;
  if (!slope->is_number() || !(slope->get<double>() >= 0.0)) {
    throw FormatError(name + ": env_args field.funnel_slope = " + slope->dump() +
                      ": expected a number >= 0");
  }
  return slope->get<double>();
}

void DaggerRun::Impl::check_pair(const nn::Model& model, const dataset::Reader& reader,
                                 const std::string& model_name) const {
  const nn::Architecture& a = model.architecture;
  const dataset::ImageFormat f = reader.image_format();
  if (a.input_size != f.width || a.input_size != f.height || a.input_channels() != f.channels) {
    throw ConfigError(model_name + ": takes " + std::to_string(a.input_size) + "x" +
                      std::to_string(a.input_size) + "x" + std::to_string(a.input_channels()) +
                      " images, but " + reader.name() + " holds " + std::to_string(f.height) + "x" +
                      std::to_string(f.width) + "x" + std::to_string(f.channels));
  }
  if (!model.label_normalization) {
    throw FormatError(model_name +
                      ": no label normalisation: expected a model written by "
                      "seegrasp train");
  }
  for (std::size_t i = 0; i < 4; ++i) {
    if (model.label_normalization->action_min[i] != reader.action_min()[i] ||
        model.label_normalization->action_max[i] != reader.action_max()[i]) {
      throw ConfigError(model_name + ": its label normalisation (output " + std::to_string(i) +
                        ": [" + std::to_string(model.label_normalization->action_min[i]) + ", " +
                        std::to_string(model.label_normalization->action_max[i]) +
                        "]) differs from " + reader.name() + "'s action_min/action_max ([" +
                        std::to_string(reader.action_min()[i]) + ", " +
                        std::to_string(reader.action_max()[i]) +
                        "]): expected the dataset the model was trained on");
    }
  }
  // The yaw labels: the rollouts record the model's yaw output range, the aggregate keeps the
  // dataset's, so the two must be one (and both present or both absent).
  const double model_yaw = model.label_normalization->yaw_rate_limit;
  if (model_yaw != reader.yaw_rate_limit()) {
    std::ostringstream m;
    m << model_name << ": ";
    if (model_yaw > 0.0) {
      m << "turns the hand (yaw_rate_limit " << model_yaw << " rad/s)";
    } else {
      m << "has no yaw output";
    }
    m << ", but " << reader.name() << " ";
    if (reader.has_yaw()) {
      m << "holds yaw labels over +-" << reader.yaw_rate_limit() << " rad/s";
    } else {
      m << "holds no yaw labels";
    }
    m << " (/data attribute yaw_rate_limit): expected the dataset the model was trained on";
    throw ConfigError(m.str());
  }
  // The rollouts and the aggregate assume the fixed target disc (checked again per round).
  if (model.setup && model.setup->per_camera_target()) {
    std::ostringstream m;
    m << model_name << ": trained with per-camera targets (target_reference_fov_deg "
      << model.setup->target_reference_fov_deg
      << "): dagger labels rollouts against the fixed target disc only; expected a model "
         "trained without --per-camera-target";
    throw ConfigError(m.str());
  }
  // The width labels' scale: the rollouts record widths at the model's opening (what the
  // controller commands), which must be the dataset's (what its labels mean).
  const Json env = Json::parse(reader.env_args(), nullptr, false);
  const auto recorded = env.is_object() ? env.find("gripper_max_width_m") : env.end();
  if (env.is_object() && recorded != env.end() && recorded->is_number()) {
    const double opening = model.setup.value_or(nn::ModelSetup{}).gripper_max_width;
    if (recorded->get<double>() != opening) {
      std::ostringstream m;
      m << model_name << ": opens to gripper_max_width " << opening << " m"
        << (model.setup ? "" : " (the defaults of a file that records no setup)") << ", but "
        << reader.name() << " was made with " << recorded->get<double>()
        << " m (env_args gripper_max_width_m): expected the dataset the model was trained on";
      throw ConfigError(m.str());
    }
  }
}

Json DaggerRun::Impl::identity() const {
  Json j;
  j["format"] = kRunFormat;
  j["version"] = 1;
  j["result_fields"] = Json::parse(result_fields_json(config));
  j["model"] = config.model.string();
  j["model_fnv1a64"] = model_hash;
  j["dataset"] = config.dataset.string();
  j["dataset_fingerprint"] = dataset_hash;
  j["dataset_content_digest"] = dataset_digest;
  return j;
}

void DaggerRun::Impl::inspect_folder() const {
  const fs::path path = config.run_dir / "config.json";
  if (!fs::exists(path)) return;
  if (!config.resume) {
    throw ConfigError(config.run_dir.string() +
                      " already holds a DAgger run (config.json): "
                      "pass --resume to continue it, or choose another --out");
  }
  const Json saved = read_json(path);
  if (saved.value("format", "") != kRunFormat) {
    throw FormatError(path.string() + ": not a seegrasp dagger run folder's config.json");
  }
  const Json now = identity();
  std::vector<std::string> differences;
  const Json& a = saved["result_fields"];
  const Json& b = now["result_fields"];
  for (const auto& [key, value] : b.items()) {
    if (!a.contains(key) || a[key] != value) {
      differences.push_back(key + ": " + (a.contains(key) ? a[key].dump() : "absent") +
                            " in the run folder, " + value.dump() + " now");
    }
  }
  if (saved.value("model_fnv1a64", "") != model_hash) {
    differences.push_back("model: " + config.model.string() +
                          " has other contents than the run's starting model");
  }
  // Runs started by an older seegrasp recorded no content digest: those compare without it.
  if (saved.value("dataset_fingerprint", "") != dataset_hash ||
      (saved.contains("dataset_content_digest") &&
       saved.value("dataset_content_digest", "") != dataset_digest)) {
    differences.push_back("dataset: " + config.dataset.string() +
                          " has other contents than the run's starting dataset");
  }
  if (!differences.empty()) {
    std::string text = config.run_dir.string() + " holds a DAgger run with other settings:";
    for (const std::string& d : differences) text += "\n  " + d;
    throw ConfigError(text);
  }
}

}  // namespace seegrasp::dagger
