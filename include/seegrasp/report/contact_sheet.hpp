#pragma once
// A PNG grid of sample images with their labels drawn on them, so a person can look at the data.
#include <cstdint>
#include <filesystem>

#include "seegrasp/dataset/reader.hpp"

namespace seegrasp::report {

struct ContactSheetOptions {
  int samples = 48;    // tiles after the first (which shows demo 0's target image), >= 1
  int min_tile = 128;  // pixels; small images are scaled up by an integer factor to reach it
  int columns = 0;     // 0: about square

  void validate() const;  // throws ConfigError naming the field
};

// Picks `samples` samples spread evenly over the file (deterministic), draws each with its demo,
// sample index and normalised label [vx, vy, vz, width], and writes the PNG atomically. Throws
// ConfigError for bad options, FormatError for a corrupt sample, FileError if the PNG cannot be
// written.
void write_contact_sheet(const dataset::Reader& reader, const std::filesystem::path& png,
                         const ContactSheetOptions& options = {});

}  // namespace seegrasp::report
