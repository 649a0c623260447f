#include "seegrasp/expert/dataset_generation.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "dataset_writer_config.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/dataset/writer.hpp"
#include "seegrasp/expert/demo_generator.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/robot_description.hpp"

namespace seegrasp::expert {

void GenerationOptions::validate() const {
  constexpr const char* where = "GenerationOptions";
  // A billion pairs is some 10 TB of images; more is a typo (or "-1" read as 2^64 - 1).
  if (pairs < 1 || pairs > kMaxPairs) check::fail(where, "pairs", pairs, "an integer in [1, 1e9]");
  if (threads < 0 || threads > 1024) check::fail(where, "threads", threads, "0 (all) .. 1024");
  check::in_range(where, "valid_fraction", valid_fraction, 0.0, 1.0);
  if (compression_level < 0 || compression_level > 9) {
    check::fail(where, "compression_level", compression_level, "an integer in [0, 9]");
  }
  check::positive(where, "progress_interval_s", progress_interval_s);
}

namespace {

using Clock = std::chrono::steady_clock;

// Decides, strictly in index order, which demonstrations go into the file: demo i is kept iff the
// demos before it hold fewer than `pairs` samples. Workers wait here for the lower indices, so
// the decision never depends on which worker finished first.
class Ledger {
 public:
  explicit Ledger(std::uint64_t pairs) : pairs_(pairs) {}

  // Blocks until every index below `index` is decided; returns whether demo `index` (of
  // `samples` samples) is kept, or nullopt if the run stopped meanwhile (cancel or failure).
  std::optional<bool> decide(std::uint64_t index, std::uint64_t samples,
                             const std::atomic<bool>* cancel) {
    std::unique_lock lock(mutex_);
    // Polling with a timeout: a signal handler can set `cancel` but cannot notify.
    while (decided_ != index && !failed_ && !done_) {
      if (cancel != nullptr && cancel->load()) return std::nullopt;
      changed_.wait_for(lock, std::chrono::milliseconds(50));
    }
    if (failed_ || (cancel != nullptr && cancel->load())) return std::nullopt;
    if (done_) return false;  // enough samples before this index
    decided_ = index + 1;
    kept_pairs_ += samples;
    ++kept_demos_;
    if (kept_pairs_ >= pairs_) done_ = true;
    changed_.notify_all();
    return true;
  }

  void fail() {
    std::lock_guard lock(mutex_);
    failed_ = true;
    changed_.notify_all();
  }

  bool stopped() const {
    std::lock_guard lock(mutex_);
    return done_ || failed_;
  }

  GenerationProgress progress(double seconds) const {
    std::lock_guard lock(mutex_);
    return {kept_pairs_, kept_demos_, seconds};
  }

 private:
  const std::uint64_t pairs_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::uint64_t decided_ = 0;
  std::uint64_t kept_pairs_ = 0;
  std::uint64_t kept_demos_ = 0;
  bool done_ = false;
  bool failed_ = false;
};

struct WorkerStats {
  std::uint64_t discarded = 0, unconverged = 0, attempts = 0, clipped = 0, noisy = 0,
                undetected = 0;
  std::uint64_t min_samples = ~std::uint64_t{0}, max_samples = 0;
};

}  // namespace

GenerationStats generate_dataset(const std::filesystem::path& path, const GeneratorConfig& config,
                                 const GenerationOptions& options) {
  config.validate();
  options.validate();
  const Clock::time_point start = Clock::now();
  const int threads = detail::worker_threads(options);
  std::vector<DemoGenerator> generators = detail::make_generators(config, options, threads);

  dataset::WriterConfig wc =
      detail::dataset_writer_config(config, options, generators.front().image_format());
  wc.compression_threads = 0;  // the workers compress their own demos: no extra threads
  wc.max_pending_demos = 2 * threads + 2;
  dataset::Writer writer(path, wc);
  const dataset::ImageFormat format = wc.image;

  Ledger ledger(options.pairs);
  std::atomic<std::uint64_t> next_index{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  std::vector<WorkerStats> stats(static_cast<std::size_t>(threads));
  const std::atomic<bool>* cancel = options.cancel;
  auto cancelled = [cancel] { return cancel != nullptr && cancel->load(); };

  auto work = [&](int t) {
    WorkerStats& ws = stats[static_cast<std::size_t>(t)];
    try {
      while (!ledger.stopped() && !cancelled()) {
        const std::uint64_t index = next_index.fetch_add(1);
        DemoResult r = generators[static_cast<std::size_t>(t)].generate(options.seed, index);
        const std::uint64_t n = r.demo.num_samples;
        // Checked before the ledger: a demo the writer would refuse must not leave a gap that
        // later demos wait on.
        r.demo.validate(format, "demo " + std::to_string(index));
        const std::optional<bool> keep = ledger.decide(index, n, cancel);
        if (!keep.has_value()) return;
        if (!*keep) {
          ++ws.discarded;
          return;
        }
        ws.unconverged += r.converged ? 0 : 1;
        ws.attempts += static_cast<std::uint64_t>(r.start.attempts);
        ws.clipped += static_cast<std::uint64_t>(r.clipped_labels);
        ws.noisy += static_cast<std::uint64_t>(r.noisy_frames);
        ws.undetected += static_cast<std::uint64_t>(r.undetected_frames);
        ws.min_samples = std::min(ws.min_samples, n);
        ws.max_samples = std::max(ws.max_samples, n);
        writer.add_demo(index, std::move(r.demo));
      }
    } catch (...) {
      {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
      }
      ledger.fail();
    }
  };

  std::atomic<int> finished{0};
  std::vector<std::thread> workers;
  workers.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back([&, t] {
      work(t);
      finished.fetch_add(1);
    });
  }
  auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  // The calling thread only reports progress; workers leave once the ledger stops or on cancel.
  Clock::time_point last = Clock::now();
  while (finished.load() < threads) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (options.on_progress &&
        Clock::now() - last >= std::chrono::duration<double>(options.progress_interval_s)) {
      last = Clock::now();
      options.on_progress(ledger.progress(seconds()));
    }
  }
  for (std::thread& w : workers) w.join();
  if (error) std::rethrow_exception(error);  // the writer's destructor removes the temporary

  GenerationStats out;
  out.threads = threads;
  if (cancelled()) {
    out.cancelled = true;
    const GenerationProgress p = ledger.progress(seconds());
    out.pairs = p.pairs;
    out.demos = p.demos;
    out.seconds = p.seconds;
    return out;  // the writer is destroyed unfinished: its temporary is removed
  }
  writer.finish();
  for (const WorkerStats& ws : stats) {
    out.discarded_demos += ws.discarded;
    out.unconverged_demos += ws.unconverged;
    out.start_attempts += ws.attempts;
    out.clipped_labels += ws.clipped;
    out.noisy_frames += ws.noisy;
    out.undetected_frames += ws.undetected;
    if (ws.max_samples > 0) {
      out.min_samples_per_demo = out.min_samples_per_demo == 0
                                     ? ws.min_samples
                                     : std::min(out.min_samples_per_demo, ws.min_samples);
      out.max_samples_per_demo = std::max(out.max_samples_per_demo, ws.max_samples);
    }
  }
  out.pairs = writer.samples_written();
  out.demos = writer.demos_written();
  out.seconds = seconds();
  out.pairs_per_s = out.seconds > 0 ? static_cast<double>(out.pairs) / out.seconds : 0.0;
  if (options.on_progress) options.on_progress({out.pairs, out.demos, out.seconds});
  return out;
}

}  // namespace seegrasp::expert
