#pragma once
// Writes a seegrasp dataset (layout.hpp, docs/dataset.md) demonstration by demonstration, with
// image compression spread over threads and the file committed atomically.
//
//   dataset::Writer writer("D.h5", {.image = {224, 224, 3}, .env_args = config_json, ...});
//   // from any number of generator threads, each demo exactly once:
//   writer.add_demo(i, std::move(demo));
//   // then, from one thread, after every add_demo has returned:
//   writer.finish();
//
// Threading. add_demo() may be called concurrently from any threads. Each image is compressed
// (zlib, standard deflate) either in the calling thread (`compression_threads = 0`: the
// generator's own workers do it, no extra threads) or by a pool owned by the writer
// (`compression_threads = T`). Demos reach the file strictly in index order, whatever order they
// arrive in, so the file's bytes do not depend on the thread count. HDF5 (Debian's build is not
// thread-safe) is only ever called by one thread at a time: every HDF5 call of this module, the
// reader's included, holds one process-wide lock. Other code in the process must not call HDF5
// while a Writer or Reader is in use.
//
// Memory is bounded by the demos in flight, not by the dataset: add_demo() blocks while
// `max_pending_demos` demos wait to be written and its demo is not the next one to write.
// (Add demos roughly in index order from each thread; one thread adding far ahead of the
// next missing index with no other thread to add it would wait forever.)
//
// Atomicity. The file is written to temporary_path_for(path) ("<path>.tmp-<pid>") and renamed
// onto `path` by finish() only when complete. A run killed at any moment leaves nothing under
// `path` (an older file there stays untouched); constructing a Writer for `path` removes the
// temporaries of `path` left by processes that no longer exist. A writer destroyed without
// finish(), or one that failed, removes its temporary.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "seegrasp/dataset/demo.hpp"
#include "seegrasp/dataset/layout.hpp"

namespace seegrasp::dataset {

// HDF5 keeps attributes in the object header, whose messages are limited to 64 KiB.
inline constexpr std::size_t kMaxEnvArgsBytes = 60000;

struct WriterConfig {
  ImageFormat image;  // every image of the dataset; height, width in [1, 4096], channels 1 or 3

  // Label normalisation stored with the dataset: label = (value - min) / (max - min).
  std::vector<std::string> action_names = {"vx", "vy", "vz", "width"};
  std::vector<double> action_min;  // 4 values: [vx, vy, vz] m/s (camera frame), width m
  std::vector<double> action_max;  // 4 values, each > its action_min
  // rad/s: > 0 writes the yaw labels (every demo must carry them, Demo::yaw_actions) normalised
  // over +-yaw_rate_limit; 0: a dataset without yaw (no demo may carry them).
  double yaw_rate_limit = 0.0;

  // JSON of the full generator configuration and seed, stored verbatim as /data attr env_args
  // (a fixed-length string: at most kMaxEnvArgsBytes, no NUL).
  std::string env_args = "{}";

  // Fraction of the demonstrations (not samples) put in mask/valid, chosen with
  // Rng(split_seed). With >= 2 demos and a fraction > 0, each split gets at least one demo.
  double valid_fraction = 0.1;
  std::uint64_t split_seed = 0;

  // Images: one chunk per image, deflate (zlib) at this level, 0 (stored) .. 9.
  int compression_level = 1;
  // zlib's Z_RLE strategy: only run-length matches. On iconic images (discs on black) it is both
  // faster and smaller than the default strategy; set false for natural camera images.
  bool run_length_encoding = true;

  // Integrity: HDF5's Fletcher-32 checksum filter on every dataset's chunks (images after
  // deflate; labels, states and masks chunked for it) and the HDF5 1.10 file format, whose
  // metadata (object headers with the attributes, group links, chunk indexes, the superblock)
  // carry checksums too; the reader verifies both (libhdf5 the metadata). false writes the layout
  // of files from before checksums (contiguous labels and states, no checksum anywhere): for
  // comparisons and tests of how older files are read, never for data you keep.
  bool checksums = true;

  // 0: compress in the threads that call add_demo; T >= 1: a pool of T threads owned by the writer.
  int compression_threads = 0;
  // Demos held (compressed or waiting to be) before add_demo() blocks, >= 1.
  int max_pending_demos = 8;

  // Throws ConfigError naming the field ("WriterConfig.action_max[2] = ...: expected ...").
  void validate() const;
};

class Writer {
 public:
  // Validates `config`, removes stale temporaries of `path` (see above), creates the temporary
  // file. Throws ConfigError for a bad config, FileError naming the path if the file cannot be
  // created (missing folder, no permission).
  Writer(std::filesystem::path path, WriterConfig config);
  // Without finish(): stops the pool, closes and removes the temporary; `path` is untouched.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Adds demonstration `index` (0, 1, 2, ... each exactly once, in any order) as
  // /data/demo_<index>. Thread-safe; may block (see above). Throws ConfigError if `demo` fails
  // Demo::validate or `index` was added before; FileError if writing failed (disk full, I/O
  // error), in this or an earlier call from any thread: after a failure every call throws.
  void add_demo(std::size_t index, Demo demo);

  // Writes the /data attributes and the masks, closes the file and renames it onto `path`.
  // Call once, from one thread, after every add_demo() has returned. Throws Error if an index
  // below the highest added is missing or no demo was added, FileError if writing or renaming
  // failed; the temporary is removed and an older file under `path` stays.
  void finish();
  // The same with the validation split given instead of drawn (valid_fraction and split_seed
  // unused): `valid_demos` strictly ascending, each below the number of demos added; mask/train
  // holds the rest. For a file that extends another and keeps its split. Throws ConfigError for a
  // list that is not ascending or names a demo that was not added, and as finish().
  void finish(const std::vector<std::size_t>& valid_demos);

  // Progress, safe to call from any thread.
  std::size_t demos_written() const;
  std::uint64_t samples_written() const;

  const std::filesystem::path& path() const;
  const WriterConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The demo indices of the validation split for `num_demos` demos: what Writer::finish stores in
// mask/valid (sorted ascending; mask/train holds the rest, also ascending).
std::vector<std::size_t> choose_valid_demos(std::size_t num_demos, double valid_fraction,
                                            std::uint64_t seed);

}  // namespace seegrasp::dataset
