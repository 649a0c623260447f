#pragma once
// A model: architecture + input normalisation + label normalisation + weights, and its file
// format (safetensors; tensor names and metadata keys in docs/model_format.md, "Model metadata").
//
// A Model is loaded once and never changed by computing with it: inference and training sessions
// hold their scratch memory themselves and only read the weights (the optimiser is the one thing
// that writes them, between steps).
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/image.hpp"
#include "seegrasp/nn/label_normalization.hpp"
#include "seegrasp/nn/model_setup.hpp"
#include "seegrasp/nn/parameters.hpp"

#if __cplusplus < 202002L
#error "seegrasp/nn/model.hpp needs C++20 (std::span); the control module's headers need only C++17 (docs/integration.md)"
#endif

namespace seegrasp::nn {

struct Model {
  Architecture architecture;
  InputNormalization input_normalization;
  // Present when the trainer recorded it; absent in files written by PyTorch.
  std::optional<LabelNormalization> label_normalization;
  // What it was trained for (model_setup.hpp). Written by the trainer from the dataset's
  // env_args; absent in files written before models recorded it and in PyTorch-written files.
  std::optional<ModelSetup> setup;
  Parameters weights;
  // Metadata keys this library does not interpret (the trainer's config, the dataset's id, ...):
  // kept on load and written back on save. Keys owned by the format are refused here on save.
  std::map<std::string, std::string> extra_metadata;

  // A freshly initialised model with PyTorch's default initialisation for Conv2d and Linear
  // (weights and biases uniform in +-1/sqrt(fan_in)), drawn from seegrasp::Rng(seed), each tensor
  // from its own stream (Rng::for_item(seed, tensor index)). Throws ConfigError if the
  // architecture does not validate.
  static Model random(const Architecture& architecture, std::uint64_t seed);

  // Throws ConfigError if the parts disagree (weights' layout vs architecture) or fail their own
  // validate(); FormatError if a weight is NaN or infinite.
  void validate() const;
};

struct LoadOptions {
  // The input side to use when the file does not record one (a PyTorch-written file without
  // metadata), e.g. the size of the images at hand. 0 = leave Architecture::input_size at 0.
  // Ignored when the file records its input size.
  int input_size = 0;
};

// Reads a model file. With metadata (written by save_model) the architecture comes from it and is
// checked against the tensor shapes; without (a PyTorch state_dict saved with safetensors) it is
// inferred from the shapes: input channels from features.0.weight, the width multiplier from its
// output channels, the head from head.*.weight.
// Throws FileError (cannot read), FormatError naming the file and the tensor or key (malformed
// container, missing/unexpected tensor, wrong shape, NaN/Inf value, bad metadata value).
Model load_model(const std::filesystem::path& path, const LoadOptions& options = {});

// Writes `model` atomically (temp + fsync + rename), float32, with full metadata.
// Throws ConfigError (model fails validate()), FileError naming the path.
void save_model(const Model& model, const std::filesystem::path& path);

// The metadata save_model() writes for `model` (the format's keys plus extra_metadata).
std::map<std::string, std::string> model_metadata(const Model& model);

}  // namespace seegrasp::nn
