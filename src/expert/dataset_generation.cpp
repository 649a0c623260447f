#include "seegrasp/expert/dataset_generation.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "dataset_writer_config.hpp"
#include "generation_tally.hpp"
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

bool cancelled(const GenerationOptions& options) {
  return options.cancel != nullptr && options.cancel->load();
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The workers: each takes the next index, makes that demonstration, and writes it if the ledger
// keeps it; they leave once the ledger stops, on cancel, or when one fails.
class DemoWorkers {
 public:
  DemoWorkers(std::vector<DemoGenerator>& generators, const GenerationOptions& options,
              Ledger& ledger, dataset::Writer& writer, const dataset::ImageFormat& format)
      : generators_(generators),
        options_(options),
        ledger_(ledger),
        writer_(writer),
        format_(format),
        tallies_(generators.size()) {}

  // Runs one worker per generator; the calling thread only reports progress, then joins them.
  void run(Clock::time_point start) {
    const int threads = static_cast<int>(generators_.size());
    std::atomic<int> finished{0};
    std::vector<std::thread> workers;
    workers.reserve(static_cast<std::size_t>(threads));
    for (int t = 0; t < threads; ++t) {
      workers.emplace_back([&, t] {
        work(t);
        finished.fetch_add(1);
      });
    }
    Clock::time_point last = Clock::now();
    while (finished.load() < threads) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (options_.on_progress &&
          Clock::now() - last >= std::chrono::duration<double>(options_.progress_interval_s)) {
        last = Clock::now();
        options_.on_progress(ledger_.progress(seconds_since(start)));
      }
    }
    for (std::thread& w : workers) w.join();
  }

  // After run(): a worker's exception, if one failed.
  void rethrow_failure() const {
    if (error_) std::rethrow_exception(error_);
  }

  detail::GenerationTally tally() const {
    detail::GenerationTally total;
    for (const detail::GenerationTally& t : tallies_) total.add(t);
    return total;
  }

 private:
  void work(int t) {
    detail::GenerationTally& tally = tallies_[static_cast<std::size_t>(t)];
    try {
      while (!ledger_.stopped() && !cancelled(options_)) {
        const std::uint64_t index = next_index_.fetch_add(1);
        DemoResult r = generators_[static_cast<std::size_t>(t)].generate(options_.seed, index);
        const std::uint64_t n = r.demo.num_samples;
        // Checked before the ledger: a demo the writer would refuse must not leave a gap that
        // later demos wait on.
        r.demo.validate(format_, "demo " + std::to_string(index));
        const std::optional<bool> keep = ledger_.decide(index, n, options_.cancel);
        if (!keep.has_value()) return;
        if (!*keep) {
          tally.discard();
          return;
        }
        tally.keep(r, n);
        writer_.add_demo(index, std::move(r.demo));
      }
    } catch (...) {
      {
        std::lock_guard lock(error_mutex_);
        if (!error_) error_ = std::current_exception();
      }
      ledger_.fail();
    }
  }

  std::vector<DemoGenerator>& generators_;
  const GenerationOptions& options_;
  Ledger& ledger_;
  dataset::Writer& writer_;
  const dataset::ImageFormat format_;
  std::atomic<std::uint64_t> next_index_{0};
  std::mutex error_mutex_;
  std::exception_ptr error_;
  std::vector<detail::GenerationTally> tallies_;  // by worker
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

  Ledger ledger(options.pairs);
  DemoWorkers workers(generators, options, ledger, writer, wc.image);
  workers.run(start);
  workers.rethrow_failure();  // the writer's destructor removes the temporary

  GenerationStats out;
  out.threads = threads;
  if (cancelled(options)) {
    out.cancelled = true;
    const GenerationProgress p = ledger.progress(seconds_since(start));
    out.pairs = p.pairs;
    out.demos = p.demos;
    out.seconds = p.seconds;
    return out;  // the writer is destroyed unfinished: its temporary is removed
  }
  writer.finish();
  workers.tally().write_to(out);
  out.seconds = seconds_since(start);
  out.pairs_per_s = out.seconds > 0 ? static_cast<double>(out.pairs) / out.seconds : 0.0;
  if (options.on_progress) options.on_progress({out.pairs, out.demos, out.seconds});
  return out;
}

}  // namespace seegrasp::expert
