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
  bool json = false;                    // print the summary as JSON instead of text
};

// Each prints the summary to stdout and throws seegrasp::Error if the file fails its checks.
void inspect_model(const InspectOptions& options);
void inspect_dataset(const InspectOptions& options);

}  // namespace seegrasp::cli
