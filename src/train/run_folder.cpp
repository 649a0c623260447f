#include "run_folder.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/untrusted_text.hpp"

namespace seegrasp::train::detail {

namespace fs = std::filesystem;

namespace {

// FNV-1a, 64 bits: a fingerprint for "is this the same file / the same run", not security.
struct Fnv {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  void add(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ULL;
  }
  void add(std::string_view s) { add(s.data(), s.size()); }
  std::string hex() const {
    char buffer[20];
    std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
    return buffer;
  }
};

}  // namespace

std::string hash_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path.string() + ": cannot open for reading");
  Fnv f;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    f.add(buffer.data(), static_cast<std::size_t>(in.gcount()));
  }
  return f.hex();
}

Json dataset_fingerprint(const dataset::Reader& reader) {
  Fnv labels, demos;
  for (const auto& d : reader.demos()) {
    demos.add(&d.demo, sizeof d.demo);
    demos.add(&d.num_samples, sizeof d.num_samples);
    const auto a = reader.actions(d.demo);
    labels.add(a.data(), a.size_bytes());
  }
  Fnv splits;
  for (const auto& name : {"train", "valid"}) {
    const auto& s = reader.split(name);
    splits.add(name);
    splits.add(s.data(), s.size() * sizeof(std::uint32_t));
  }
  Fnv env;
  env.add(reader.env_args());
  const auto f = reader.image_format();
  Json j;
  j["file"] = fs::path(reader.name()).filename().string();
  j["samples"] = reader.total_samples();
  j["demos"] = reader.demos().size();
  j["image"] = {f.height, f.width, f.channels};
  j["train_demos"] = reader.split("train").size();
  j["valid_demos"] = reader.split("valid").size();
  j["action_min"] = reader.action_min();
  j["action_max"] = reader.action_max();
  j["demos_hash"] = demos.hex();
  j["labels_hash"] = labels.hex();
  j["splits_hash"] = splits.hex();
  j["env_args_hash"] = env.hex();
  // The images, labels and states themselves, from the checksums the file stores.
  j["content_digest"] = reader.content_digest();
  return j;
}

Json architecture_json(const nn::Architecture& a) {
  Json j;
  j["input_size"] = a.input_size;
  j["pixel_format"] = std::string(nn::pixel_format_name(a.pixel_format));
  j["width_multiplier"] = a.width_multiplier;
  j["head_hidden"] = a.head_hidden;
  j["dropout"] = a.dropout;
  j["parameters"] = a.parameter_count();
  return j;
}

std::string RunIdentity::run_hash(const TrainerConfig& config,
                                  const nn::Architecture& architecture) const {
  Fnv f;
  f.add(result_fields_json(config));
  f.add(dataset.dump());
  f.add(init_hash);
  f.add(architecture_json(architecture).dump());
  return f.hex();
}

RunFolder::RunFolder(const fs::path& run_dir)
    : config_(run_dir / "config.json"),
      log_(run_dir / "log.csv"),
      checkpoint_(run_dir / "checkpoint.safetensors"),
      model_(run_dir / "model.safetensors"),
      last_(run_dir / "last.safetensors") {}

bool RunFolder::inspect(const TrainerConfig& config, const RunIdentity& identity,
                        const std::string& run_hash, std::uint64_t steps_per_epoch,
                        nn::Parameters& weights, nn::Adam* adam, TrainerState& state,
                        const std::function<void(const std::string&)>& say) const {
  const bool has_config = fs::exists(config_);
  const bool has_checkpoint = fs::exists(checkpoint_);
  const std::string folder = config.run_dir.string();
  if (!has_config) {
    if (has_checkpoint) {
      throw FormatError(checkpoint_.string() +
                        ": a checkpoint without config.json beside it: not a run folder this "
                        "trainer wrote; choose another --out");
    }
    if (config.resume) say("no run in " + folder + " yet: starting from the beginning");
    return false;
  }
  if (!config.resume) {
    throw ConfigError(folder +
                      " already holds a training run (config.json): pass --resume to "
                      "continue it, or choose another --out");
  }
  const std::string saved_text = read_file(config_, 16 << 20);
  check_json_nesting(saved_text, config_.string());
  const Json saved = Json::parse(saved_text, nullptr, false);
  if (!saved.is_object() || !saved.contains("config") || !saved.contains("dataset")) {
    throw FormatError(config_.string() + ": not a run configuration written by the trainer");
  }
  const TrainerConfig before = config_from_json(saved["config"].dump(), config_.string());
  std::vector<std::string> problems = result_differences(before, config);
  Json now = identity.dataset;
  if (saved["dataset"].is_object() && !saved["dataset"].contains("content_digest")) {
    now.erase("content_digest");
    say("the run in " + folder + " was started by an older seegrasp that recorded no digest of "
        "the dataset's images: only its labels, splits and configuration are compared");
  }
  if (saved["dataset"] != now) {
    const bool data_only = saved["dataset"].is_object() &&
                           saved["dataset"].value("labels_hash", "") == now.value("labels_hash", "") &&
                           saved["dataset"].value("content_digest", "") != now.value("content_digest", "");
    problems.push_back("dataset: " + config.dataset.string() +
                       " has other contents than the dataset the run was started on (" +
                       saved["dataset"].value("file", std::string("?")) + ")" +
                       (data_only ? ": the same labels, but other images or states" : ""));
  }
  if (saved.value("init_hash", std::string()) != identity.init_hash && !config.init.empty() &&
      !before.init.empty()) {
    problems.push_back("init: " + config.init.string() +
                       " has other contents than when the run started");
  }
  if (!problems.empty()) {
    std::string text = folder +
                       " was started with another configuration; --resume needs the "
                       "same (or choose another --out):";
    for (const auto& p : problems) text += "\n  " + p;
    throw ConfigError(text);
  }
  if (!has_checkpoint) {
    say("no checkpoint in " + folder + " yet: starting from the beginning");
    return false;
  }
  state = read_checkpoint(checkpoint_, weights, adam);
  if (state.run_hash != run_hash) {
    throw FormatError(checkpoint_.string() +
                      ": the checkpoint belongs to another run than config.json describes");
  }
  std::ostringstream note;
  note << "resuming " << folder << " from its checkpoint at step " << state.step << " (epoch "
       << static_cast<double>(state.step) / double(steps_per_epoch) << ")";
  say(note.str());
  return true;
}

}  // namespace seegrasp::train::detail
