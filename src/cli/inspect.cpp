#include "inspect.hpp"

#include <array>
#include <fstream>

#include "command.hpp"
#include "vocabulary.hpp"
#if defined(SEEGRASP_HAVE_NN)
#include "seegrasp/nn/safetensors.hpp"
#endif
#if defined(SEEGRASP_HAVE_TRAIN)
#include "seegrasp/train/checkpoint.hpp"
#endif
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::cli {

bool write_inspect_json(const InspectOptions& options, const std::string& json) {
  write_json_output(options.json, json);
  return options.json == "-";
}

namespace {

constexpr const char* kBareJson = "\x01--json without a file";

bool starts_with_hdf5_signature(const std::filesystem::path& path) {
  static constexpr std::array<char, 8> kSignature = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> head{};
  in.read(head.data(), head.size());
  return in.gcount() == static_cast<std::streamsize>(head.size()) && head == kSignature;
}

// A safetensors file: a trainer's checkpoint (its metadata says so) or a model.
bool is_checkpoint(const std::filesystem::path& path) {
#if defined(SEEGRASP_HAVE_TRAIN)
  return train::is_checkpoint_metadata(nn::safetensors::Reader::open(path).metadata());
#else
  (void)path;
  return false;
#endif
}

void run_inspect(const InspectOptions& options) {
  regular_file_size(options.file);  // missing, a FIFO, a device or a directory: refused here
  if (!options.json.empty() && options.json != "-") check_output_path(options.json, "--json");
  if (starts_with_hdf5_signature(options.file)) {
#ifdef SEEGRASP_HAVE_DATASET
    inspect_dataset(options);
#else
    throw Error(options.file.string() + ": HDF5 datasets need the dataset module, not built");
#endif
    return;
  }
  if (!options.contact_sheet.empty()) {
    throw ConfigError("--contact-sheet applies to datasets; " + options.file.string() +
                      " is not an HDF5 file");
  }
#ifdef SEEGRASP_HAVE_NN
  if (is_checkpoint(options.file)) {
    inspect_checkpoint(options);
  } else {
    inspect_model(options);
  }
#else
  throw Error(options.file.string() + ": model files need the nn module, not built");
#endif
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto options = std::make_shared<InspectOptions>();
  auto* cmd = app.add_subcommand(
      "inspect",
      "Check a model or a training checkpoint (.safetensors) or a dataset (.h5) and print its "
      "summary: architecture, parameter count and metadata for a model; step, epoch, validation "
      "and optimiser for a checkpoint; demos, samples, image format, label limits and splits for "
      "a dataset. Exits non-zero if the file fails a check.");
  cmd->add_option("file", options->file, "Model, checkpoint or dataset file")->required();
  cmd->add_option("--contact-sheet", options->contact_sheet,
                  "Datasets: write a PNG grid of sample images with their labels");
  cmd->add_option("--samples", options->contact_sheet_samples,
                  "Datasets: number of samples on the contact sheet")
      ->default_val(48)
      ->check(CLI::Range(1, 1024));
  // A bare --json (a flag before version 1) is refused with the new spelling named.
  cmd->add_option("--json", options->json,
                  "Also write the summary as JSON to FILE (atomically); - prints the JSON instead "
                  "of the text")
      ->expected(0, 1)
      ->default_str(kBareJson);
  cmd->callback([options] {
    if (options->json == kBareJson) {
      RetiredOptions::refuse("inspect --json takes a file since seegrasp 1.0: --json FILE, or "
                             "--json - to print the JSON instead of the text");
    }
    run_inspect(*options);
  });
}

}  // namespace seegrasp::cli
