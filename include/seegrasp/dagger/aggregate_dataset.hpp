#pragma once
// The aggregate dataset of DAgger (D_0 ∪ D_1 ∪ ... ∪ D_k): a new file that holds every
// demonstration of the previous one -- same layout, same images, labels and states, same split
// -- followed by this round's demonstrations, written through dataset::Writer (so atomically:
// nothing appears under the final name before finish()). The previous file is only read.
//
// The round is recorded in the /data attribute env_args (a JSON object: the generator's
// configuration as it was, plus)
//   "dagger": {"rounds": [{"round": k, "first_demo": i, "beta": ..., ...}, ...]}
// Round k's demonstrations are demo_<first_demo of k> up to the next round's first_demo (the last
// round: to the end); demos below the first round's first_demo are the starting dataset's.
//
// The split: the previous file's mask/valid stays mask/valid; of this round's demonstrations,
// round(valid_fraction * n) chosen by dataset::choose_valid_demos(n, valid_fraction, split_seed)
// join it; everything else is mask/train. Demo indices are renumbered contiguously in file order
// if the previous file had gaps (ours never do).
//
// Threading: one thread adds demos; compression runs on the writer's pool.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "seegrasp/dataset/demo.hpp"
#include "seegrasp/dataset/layout.hpp"

namespace seegrasp::dagger {

struct AggregateOptions {
  // The JSON object appended to env_args' dagger.rounds ("first_demo" is added).
  std::string round_record = "{}";
  double valid_fraction = 0.1;  // of this round's demonstrations, in [0, 1)
  std::uint64_t split_seed = 0;
  int compression_threads = 2;  // >= 1
};

class AggregateDataset {
 public:
  // Opens `previous` (FileError/FormatError as dataset::Reader), copies all its demonstrations
  // into the temporary of `out`, and is then ready for this round's. Throws FormatError if
  // previous's env_args is not a JSON object, ConfigError for bad options.
  AggregateDataset(const std::filesystem::path& previous, const std::filesystem::path& out,
                   const AggregateOptions& options);
  // Without finish(): the temporary is removed; `out` stays as it was.
  ~AggregateDataset();
  AggregateDataset(const AggregateDataset&) = delete;
  AggregateDataset& operator=(const AggregateDataset&) = delete;

  dataset::ImageFormat image_format() const;
  // The index the next added demonstration gets (= the previous file's demo count at first).
  std::size_t next_index() const;
  std::size_t first_new_demo() const;
  // The target image every previous demonstration shares (empty if they differ).
  const std::vector<std::uint8_t>& shared_target() const;

  // Appends one demonstration. Throws ConfigError if it does not fit the layout (Demo::validate)
  // or the image format, FileError if writing failed.
  void add(dataset::Demo&& demo);
  // Writes the split and env_args' record and renames the file onto `out`. Throws Error without
  // any new demonstration, FileError if writing failed.
  void finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The rounds recorded in a dataset's env_args (empty for a dataset no DAgger round extended):
// each record's JSON text, in order. Throws FormatError if env_args is not JSON.
std::vector<std::string> recorded_rounds(const std::string& env_args, const std::string& name);

}  // namespace seegrasp::dagger
