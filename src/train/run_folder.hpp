#pragma once
// Internal to seegrasp::train: the run folder (config.run_dir) and what identifies a run, kept
// apart from the training loop. A run is identified by its result fields (trainer_config.hpp),
// the dataset's fingerprint, the init file's contents and the architecture; config.json records
// them when the run starts, and --resume continues a run only if all of them are the same.
//
// The files: config.json, log.csv, checkpoint.safetensors, model.safetensors, last.safetensors
// (trainer.hpp describes them). Only rank 0 writes.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/optimizer.hpp"
#include "seegrasp/nn/parameters.hpp"
#include "seegrasp/train/checkpoint.hpp"
#include "seegrasp/train/trainer_config.hpp"

namespace seegrasp::train::detail {

using Json = nlohmann::ordered_json;

// FNV-1a (64-bit) of a file's bytes, as 16 hex digits; throws FileError if it cannot be read.
std::string hash_file(const std::filesystem::path& path);

// What identifies the dataset's contents without reading every image: its shape, its splits and
// its labels (16 bytes a sample), and the generator's configuration.
Json dataset_fingerprint(const dataset::Reader& reader);

// The architecture as config.json records it.
Json architecture_json(const nn::Architecture& architecture);

// What identifies a run.
struct RunIdentity {
  Json dataset;           // dataset_fingerprint()
  std::string init_hash;  // hash_file(config.init), "" when training from scratch
  // One hash of the result fields, the dataset, the init file and the architecture: written
  // into every checkpoint, so that a checkpoint from another run is refused.
  std::string run_hash(const TrainerConfig& config, const nn::Architecture& architecture) const;
};

class RunFolder {
 public:
  explicit RunFolder(const std::filesystem::path& run_dir);

  const std::filesystem::path& config_path() const { return config_; }
  const std::filesystem::path& log_path() const { return log_; }
  const std::filesystem::path& checkpoint_path() const { return checkpoint_; }
  const std::filesystem::path& model_path() const { return model_; }
  const std::filesystem::path& last_path() const { return last_; }

  // Decides how the run starts, before anything is written. A folder without config.json starts
  // a new run (a checkpoint without one is refused: FormatError). A folder with one needs
  // config.resume (else ConfigError), the same result fields, dataset and init file (else
  // ConfigError listing the differences); then its checkpoint, if any, is read into `weights`,
  // `adam` (null for SGD) and `state` and must belong to `run_hash` (else FormatError). Returns
  // true when it resumed from a checkpoint. `say` gets the notes for the user.
  bool inspect(const TrainerConfig& config, const RunIdentity& identity,
               const std::string& run_hash, std::uint64_t steps_per_epoch, nn::Parameters& weights,
               nn::Adam* adam, TrainerState& state,
               const std::function<void(const std::string&)>& say) const;

 private:
  std::filesystem::path config_, log_, checkpoint_, model_, last_;
};

}  // namespace seegrasp::train::detail
