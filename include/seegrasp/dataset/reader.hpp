#pragma once
// Reads a seegrasp dataset (layout.hpp, docs/dataset.md) without ever loading it whole: the
// constructor checks the layout, then images are streamed chunk by chunk into caller buffers.
//
//   dataset::Reader reader("D.h5");
//   SampleIndex train(reader, "train");             // sample_index.hpp
//   std::vector<SampleRef> batch = ...;              // e.g. train[k] for shuffled k
//   std::vector<std::uint8_t> images(batch.size() * reader.image_format().bytes());
//   std::vector<float> labels(batch.size() * kActionDim);
//   reader.read_samples(batch, images, labels);
//
// What the constructor checks (FormatError naming the file, the object path, the expected and the
// found value; nothing large is allocated before the check that bounds it):
//   - an HDF5 file (not truncated: HDF5's end-of-file check), /data with format =
//     "seegrasp-dataset" and version = 1, total, env_args, action_names[4], action_min[4],
//     action_max[4] with every min < max, all finite;
//   - every child of /data is a group demo_<i>, at least one; each has num_samples N in
//     [1, max_samples_per_demo], ball_radius > 0, and every dataset of the layout with its dtype
//     (class and size) and shape, the same N in all of them;
//   - the image size (H, W <= max_image_side, C = 1 or 3) equal in every demo and in its target;
//   - the storage accounts for the data: every chunk written, contiguous data inside the file,
//     compact data of the claimed size, chunks no larger than a fixed shape nor than
//     max_chunk_bytes decompressed, only filters this HDF5 build has;
//   - strings (attributes, masks) fixed- or variable-length (h5py's str), within size limits;
//     variable-length ones sit in HDF5's global heap, whose parser crashes on some corrupt
//     files: the checker process of ReaderOptions::isolate reads them first;
//   - total = the sum of N; mask/train and mask/valid exist, name existing demos, no demo twice;
//   - the labels (read at open, 16 bytes a sample) finite and in [0, 1].
// Image data and states are checked when read (a corrupt chunk throws FormatError naming the demo
// and sample); audit_dataset() (audit.hpp) reads everything. Every chunk that carries HDF5's
// Fletcher-32 checksum (all of those seegrasp writes) is verified when read: a mismatch is a
// FormatError naming the dataset and the chunk.
//
// Threading: every const member function is thread-safe, so a loader may run several prefetch
// threads on one Reader. HDF5 calls are serialised by the module's process-wide lock, but
// decompression runs outside it, in the calling threads, in parallel.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/dataset/demo.hpp"
#include "seegrasp/dataset/layout.hpp"

namespace seegrasp::dataset {

struct ReaderOptions {
  // Decompressed image chunks kept for reuse (bytes); 0 disables the cache. Useful when a file's
  // chunks hold several images (files rewritten by other tools) or for repeated validation passes.
  std::size_t cache_bytes = std::size_t{32} << 20;
  // Open image datasets kept between reads (saves re-opening them in file order), >= 1.
  int open_datasets = 64;
  // Sanity limits checked before anything is allocated.
  int max_image_side = 4096;                      // pixels
  std::uint64_t max_samples_per_demo = 1u << 24;  // N
  std::uint64_t max_demos = 1u << 24;
  std::size_t max_chunk_bytes = std::size_t{64} << 20;      // one decompressed chunk
  std::size_t max_attribute_bytes = std::size_t{16} << 20;  // env_args and other strings

  // Containment (core/helper_process.hpp): before libhdf5 opens the file in this process, the
  // checker program seegrasp-dataset-check opens it with the same options and checks and reads
  // every demo's states and target image. A crash or a hang of libhdf5 on a corrupt file then
  // ends that process, and the constructor throws FormatError naming the signal, instead of
  // taking this one down. The checker is started with posix_spawn (a fresh program, never a
  // fork of this threaded process), so it is safe from any thread. Costs one more open of the
  // file (docs/dataset.md measures it); turn it off only for files you trust.
  bool isolate = true;
  double isolation_timeout_s = 120.0;  // s, > 0: how long the checker may take
  // The checker's path; empty: $SEEGRASP_DATASET_CHECKER, else where this build tree or an
  // installation puts it (libexec/seegrasp/, found relative to the library). A new option
  // above must also reach the checker (src/dataset/isolation.cpp).
  std::filesystem::path checker{};

  // Throws ConfigError naming the field.
  void validate() const;
};

// One sample: demonstration `demo` (the i of /data/demo_<i>) and its sample `index` (< N).
struct SampleRef {
  std::uint32_t demo = 0;
  std::uint32_t index = 0;
  bool operator==(const SampleRef&) const = default;
};

struct DemoInfo {
  std::uint32_t demo = 0;         // i of /data/demo_<i>
  std::string name;               // "demo_<i>"
  std::uint64_t num_samples = 0;  // N
  double ball_radius = 0.0;       // m
};

class Reader {
 public:
  // Opens and validates `path`. Throws FileError if it cannot be read, FormatError if it is not a
  // valid seegrasp dataset (see above), ConfigError for bad options.
  explicit Reader(const std::filesystem::path& path, ReaderOptions options = {});
  // The same from a file image in memory (HDF5's core driver; the bytes are copied). `name` is
  // used in messages. For fuzzing and for tests.
  static Reader from_memory(std::string_view bytes, std::string name, ReaderOptions options = {});

  ~Reader();
  Reader(Reader&&) noexcept;
  Reader& operator=(Reader&&) noexcept;

  // What the file was opened as (the path, or `name` for from_memory).
  const std::string& name() const;

  ImageFormat image_format() const;
  std::uint64_t total_samples() const;
  // In index order (demo_0, demo_1, ...; gaps allowed).
  const std::vector<DemoInfo>& demos() const;
  // Throws ConfigError if there is no demo_<demo>.
  const DemoInfo& demo(std::uint32_t demo) const;

  const std::vector<std::string>& action_names() const;
  // Label limits: value = min + label * (max - min); [vx, vy, vz] m/s camera frame, width m.
  const std::array<double, kActionDim>& action_min() const;
  const std::array<double, kActionDim>& action_max() const;
  // rad/s: the yaw labels' range (/data attr yaw_rate_limit); 0 for a dataset without yaw labels.
  double yaw_rate_limit() const;
  bool has_yaw() const { return yaw_rate_limit() > 0.0; }
  // /data attr env_args, verbatim (the generator's configuration as JSON).
  const std::string& env_args() const;

  // Demo indices of mask/<split> in the file's order ("train", "valid"; other masks present in
  // the file are listed by split_names()). Throws ConfigError for an unknown split.
  const std::vector<std::uint32_t>& split(std::string_view split) const;
  std::vector<std::string> split_names() const;

  // Reads samples `refs` in order. `images`: refs.size() × H×W×C bytes (sample after sample,
  // HWC), or empty to skip images; `actions`: refs.size() × 4 normalised labels, or empty.
  // Throws ConfigError for a ref outside the file or a buffer of the wrong size, FormatError
  // naming the demo and sample for corrupt data, FileError for an I/O error.
  void read_samples(std::span<const SampleRef> refs, std::span<std::uint8_t> images,
                    std::span<float> actions) const;
  // The target image of `demo` (H×W×C bytes) into `out`. Throws as read_samples.
  void read_target_image(std::uint32_t demo, std::span<std::uint8_t> out) const;
  // The N × 4 normalised labels of `demo`, held in memory since the constructor.
  std::span<const float> actions(std::uint32_t demo) const;
  // The N normalised yaw labels of `demo` (empty without yaw), held in memory likewise.
  std::span<const float> yaw_actions(std::uint32_t demo) const;
  // All states of `demo` (N rows each; see DemoStates). Throws as read_samples.
  DemoStates read_states(std::uint32_t demo) const;

  // A fingerprint of the data (16 hex digits): changes when any stored byte of any demo's images,
  // labels or states or of the masks changes. Built from the Fletcher-32 checksum stored with
  // every chunk (4 bytes read a chunk, nothing decompressed: 0.25 s for 16 000 images where
  // reading them takes 0.86 s, build/dataset_open_benchmark), or the
  // raw bytes of data stored without one. The trainer and DAgger record it so that a resumed run
  // refuses a dataset whose data differ. Throws FormatError for a damaged chunk index.
  std::string content_digest() const;

  // How the images are stored, for `seegrasp inspect`: e.g. "deflate level 1, 1 image per chunk".
  std::string storage_summary() const;
  // The datasets holding data without a Fletcher-32 checksum, by their path below the demo
  // group ("obs/current_image", "states/time") or from the root ("/mask/train"), and
  // "metadata (HDF5 format before 1.8)" when the file's attributes and links carry no checksums;
  // empty when everything is checksummed, as in the files seegrasp writes. Older files and other
  // writers' may have none: the constructor then warns once (core/warning.hpp) and reads them as
  // before.
  std::vector<std::string> datasets_without_checksum() const;

 private:
  struct Impl;
  explicit Reader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::dataset
