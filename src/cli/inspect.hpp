#pragma once
// `seegrasp inspect FILE` looks at the file's first bytes and hands it to the model or the dataset
// inspector (each compiled in with its module).
#include <filesystem>
#include <string>

namespace seegrasp::cli {

struct InspectOptions {
  std::filesystem::path file;
  std::filesystem::path contact_sheet;  // datasets: write a grid of samples to this PNG
  int contact_sheet_samples = 48;
  // The summary as JSON to this file as well as the text, or "-": the JSON instead of the text.
  std::filesystem::path json;
};

// Each prints the summary to stdout and throws seegrasp::Error if the file fails its checks.
void inspect_model(const InspectOptions& options);
void inspect_dataset(const InspectOptions& options);
void inspect_checkpoint(const InspectOptions& options);  // a trainer's checkpoint.safetensors

// The JSON summary where --json says (write_json_output); true when it replaces the text.
bool write_inspect_json(const InspectOptions& options, const std::string& json);

}  // namespace seegrasp::cli
