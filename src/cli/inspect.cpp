#include "inspect.hpp"

#include <array>
#include <fstream>

#include "command.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::cli {
namespace {

bool starts_with_hdf5_signature(const std::filesystem::path& path) {
  static constexpr std::array<char, 8> kSignature = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> head{};
  in.read(head.data(), head.size());
  return in.gcount() == static_cast<std::streamsize>(head.size()) && head == kSignature;
}

void run_inspect(const InspectOptions& options) {
  regular_file_size(options.file);  // missing, a FIFO, a device or a directory: refused here
  if (starts_with_hdf5_signature(options.file)) {
#ifdef SEEGRASP_HAVE_DATASET
    inspect_dataset(options);
#else
    throw Error(options.file.string() + ": HDF5 datasets need the dataset module, not built");
#endif
  } else {
    if (!options.contact_sheet.empty()) {
      throw ConfigError("--contact-sheet applies to datasets; " + options.file.string() +
                        " is not an HDF5 file");
    }
#ifdef SEEGRASP_HAVE_NN
    inspect_model(options);
#else
    throw Error(options.file.string() + ": model files need the nn module, not built");
#endif
  }
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto options = std::make_shared<InspectOptions>();
  auto* cmd = app.add_subcommand(
      "inspect",
      "Check a model (.safetensors) or dataset (.h5) file and print its summary: architecture, "
      "parameter count and metadata for a model; demos, samples, image format, label limits and "
      "splits for a dataset. Exits non-zero if the file fails a check.");
  cmd->add_option("file", options->file, "Model or dataset file")->required();
  cmd->add_option("--contact-sheet", options->contact_sheet,
                  "Datasets: write a PNG grid of sample images with their labels");
  cmd->add_option("--samples", options->contact_sheet_samples,
                  "Datasets: number of samples on the contact sheet")
      ->default_val(48)
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--json", options->json, "Print the summary as JSON");
  cmd->callback([options] { run_inspect(*options); });
}

}  // namespace seegrasp::cli
