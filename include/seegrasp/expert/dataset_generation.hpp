#pragma once
// A whole dataset: demonstrations 0, 1, 2, ... made by worker threads (one DemoGenerator, hence one
// World, each) and written by dataset::Writer, until at least `pairs` samples are stored.
//
// Which demonstrations the file holds depends on the seed and `pairs` only: the file has demos
// 0..K-1 with K the smallest count whose samples reach `pairs`. Workers take indices in order and a
// demonstration is added only once every lower index is decided, so a worker that finished demo K
// or later throws it away. The writer stores demos in index order and its bytes do not depend on
// the thread count either (same seed, same file with 1 or 16 threads; a test compares the bytes).
//
// Memory: bounded by the demonstrations in flight (about threads + writer queue), not by `pairs`.
// Interruption: `cancel` (set from a signal handler, say) stops the workers after the
// demonstration each is making (tens of milliseconds); the writer's temporary is removed and
// nothing appears under `path`. A process killed outright leaves "<path>.tmp-<pid>", which the
// next run for `path` removes (dataset::Writer).
//
// Threading: call from one thread; it starts and joins its own workers.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>

#include "seegrasp/expert/generator_config.hpp"

namespace seegrasp::sim {
class RobotDescription;
}

namespace seegrasp::expert {

struct GenerationProgress {
  std::uint64_t pairs = 0;  // samples of the demonstrations kept so far
  std::uint64_t demos = 0;
  double seconds = 0.0;     // since the start
};

inline constexpr std::uint64_t kMaxPairs = 1'000'000'000;

struct GenerationOptions {
  std::uint64_t pairs = 1000;  // at least this many samples (whole demonstrations), 1 .. kMaxPairs
  std::uint64_t seed = 0;
  int threads = 0;             // worker threads (each with its own World); 0 = hardware threads
  double valid_fraction = 0.1;  // demonstrations in mask/valid (WriterConfig::valid_fraction)
  int compression_level = 1;    // deflate level of the images, 0..9
  // Called from the calling thread about every `progress_interval_s` and once at the end.
  std::function<void(const GenerationProgress&)> on_progress;
  double progress_interval_s = 0.2;
  // When it becomes true the run stops: the result has cancelled = true and nothing is written.
  const std::atomic<bool>* cancel = nullptr;
  // The robot (nullptr: sim::panda::load()). Shared read-only by the workers.
  const sim::RobotDescription* robot = nullptr;
  // Throws ConfigError naming the field.
  void validate() const;
};

struct GenerationStats {
  std::uint64_t pairs = 0;        // samples written
  std::uint64_t demos = 0;        // demonstrations written
  double seconds = 0.0;           // wall time of the whole run, file commit included
  double pairs_per_s = 0.0;
  int threads = 0;
  std::uint64_t discarded_demos = 0;  // made by workers beyond the last one needed
  std::uint64_t unconverged_demos = 0;  // ended at max_ticks (consistent mode)
  std::uint64_t start_attempts = 0;     // draws of start points, all demos (>= demos)
  std::uint64_t clipped_labels = 0;
  std::uint64_t noisy_frames = 0;
  std::uint64_t undetected_frames = 0;
  std::uint64_t min_samples_per_demo = 0, max_samples_per_demo = 0;
  bool cancelled = false;  // stopped by `cancel`: nothing was written
};

// Generates the dataset into `path` (atomically: see dataset::Writer). Throws ConfigError for a
// bad config or options, FileError naming the path if it cannot be written (missing folder, no
// permission, full disk), Error for a configuration whose start points cannot be reached. On any
// throw nothing is left under `path` (an older file there stays).
GenerationStats generate_dataset(const std::filesystem::path& path, const GeneratorConfig& config,
                                 const GenerationOptions& options);

}  // namespace seegrasp::expert
