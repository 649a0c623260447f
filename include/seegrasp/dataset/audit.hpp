#pragma once
// A full audit of a dataset, for `seegrasp inspect` and for anyone who wants to know a file is
// sound before hours of training: every chunk decompressed, every value looked at.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "seegrasp/dataset/layout.hpp"
#include "seegrasp/dataset/reader.hpp"

namespace seegrasp::dataset {

struct ActionStats {
  std::string name;
  double min = 0, max = 0, mean = 0;    // of the normalised labels, over every sample
  double limit_min = 0, limit_max = 0;  // the dataset's action_min/action_max (m/s or m)
};

struct SplitStats {
  std::string name;
  std::uint64_t demos = 0;
  std::uint64_t samples = 0;
};

struct DatasetAudit {
  std::uint64_t demos = 0;
  std::uint64_t samples = 0;
  ImageFormat image;
  std::string storage;  // Reader::storage_summary()
  // Reader::datasets_without_checksum(): empty when every chunk carries a Fletcher-32 checksum.
  std::vector<std::string> without_checksum;
  std::array<ActionStats, kActionDim> actions;
  std::vector<SplitStats> splits;                   // train, valid, then any others in the file
  double ball_radius_min = 0, ball_radius_max = 0;  // m
  std::uint64_t samples_per_demo_min = 0, samples_per_demo_max = 0;
  std::uint64_t env_args_bytes = 0;
  std::string env_args_digest;  // FNV-1a 64 of env_args, 16 hex digits
};

struct AuditOptions {
  // Threads decompressing demos in parallel (the Reader is thread-safe); 0: one per core.
  int threads = 0;
  // If set, gets (samples checked, total samples); called from the worker threads, one call at
  // a time.
  std::function<void(std::uint64_t, std::uint64_t)> progress = nullptr;
};

// Reads every demo fully (images, target image, labels, states) and returns the summary. Throws
// FormatError naming the file and the first demo (in index order, whatever the thread count)
// with a problem: a corrupt chunk, a NaN/inf, a decreasing time; the Reader has checked the
// layout and the labels' range already.
DatasetAudit audit_dataset(const Reader& reader, const AuditOptions& options = {});

// FNV-1a, 64-bit, as 16 lowercase hex digits: a short fingerprint of env_args.
std::string fnv1a64_hex(std::string_view bytes);

}  // namespace seegrasp::dataset
