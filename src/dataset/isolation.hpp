#pragma once
// Internal: the containment of ReaderOptions::isolate. Before libhdf5 opens an untrusted file in
// the caller's process, the checker program (seegrasp-dataset-check, isolation_main.cpp) opens it
// with the same options and checks, and reads what the constructor does not (every demo's states
// and target image). This file holds both sides of that exchange, so that they cannot disagree:
// where the program is, the arguments that carry the options, and the work it does.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/dataset/reader.hpp"

namespace seegrasp::dataset::detail {

// The checker for this process: options.checker if set, else $SEEGRASP_DATASET_CHECKER, else
// seegrasp-dataset-check where an installation or this build tree puts it, relative to the
// binary that holds this code (the shared library, or a program linked statically). Throws
// FileError naming `file` and the places it looked.
std::filesystem::path find_checker(const ReaderOptions& options, std::string_view file);

// Checks the file at `path`, or the file image `bytes` when path is null, in the checker.
void check_in_helper(const std::string& name, const ReaderOptions& options,
                     const std::filesystem::path* path, std::string_view bytes);

// The checker's side: its argument list into what to check. Throws ConfigError for a list that
// check_in_helper did not make.
struct CheckRequest {
  std::string name;
  ReaderOptions options;
  std::filesystem::path path;  // empty: the file image arrives on standard input
};
std::vector<std::string> checker_arguments(const std::string& name, const ReaderOptions& options,
                                           const std::filesystem::path* path);
CheckRequest parse_checker_arguments(const std::vector<std::string>& args);

// What the checker does with an open Reader beyond the constructor's checks: reads every demo's
// states and target image (the reads that go through libhdf5 rather than our own chunk code).
void read_everything_libhdf5_reads(const Reader& reader);

}  // namespace seegrasp::dataset::detail
