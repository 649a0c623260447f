#include "seegrasp/expert/sharded_generation.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "dataset_writer_config.hpp"
#include "generation_tally.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/dataset/writer.hpp"
#include "seegrasp/expert/demo_generator.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/robot_description.hpp"

namespace seegrasp::expert {

void ShardExchange::validate() const {
  constexpr const char* where = "ShardExchange";
  if (ranks < 1) check::fail(where, "ranks", ranks, "an integer >= 1");
  if (rank < 0 || rank >= ranks) check::fail(where, "rank", rank, "0 <= rank < ranks");
  if (!allgather) check::fail(where, "allgather", "empty", "a collective");
}

std::filesystem::path shard_path(const std::filesystem::path& out, int rank, int ranks) {
  std::filesystem::path p = out;
  p += ".shard-" + std::to_string(rank) + "-of-" + std::to_string(ranks);
  return p;
}

void remove_shards(const std::filesystem::path& out, int ranks) {
  std::error_code ec;
  for (int r = 0; r < ranks; ++r) std::filesystem::remove(shard_path(out, r, ranks), ec);
}

namespace {

using Clock = std::chrono::steady_clock;

// What the exchange carries first: this rank's state.
enum Status : std::uint64_t { Running = 0, Cancelled = 1, Failed = 2 };

// One finished local demo, kept for the statistics of the demos that end up below K.
struct Finished {
  bool done = false;
  std::uint64_t samples = 0;
  DemoResult summary;  // without the images (moved into the writer)
};

// This rank's worker threads: each takes the next local index j (demo rank + j R of the
// dataset), makes it and hands it to the shard's writer, until stopped.
class ShardWorkers {
 public:
  ShardWorkers(std::vector<DemoGenerator>& generators, const GenerationOptions& options,
               const ShardExchange& exchange, dataset::Writer& writer,
               const dataset::ImageFormat& format)
      : generators_(generators),
        options_(options),
        rank_(std::uint64_t(exchange.rank)),
        ranks_(std::uint64_t(exchange.ranks)),
        writer_(writer),
        format_(format) {}

  void start(int threads) {
    for (int t = 0; t < threads; ++t) threads_.emplace_back([this, t] { work(t); });
  }

  // Lets the workers finish the demos they are making (so the shard has no gaps), then joins.
  void stop_and_join() {
    stop_.store(true);
    for (std::thread& w : threads_) w.join();
  }

  // What this rank sends to a meeting: [status, samples of its finished prefix j = 0, 1, ...].
  std::vector<std::uint64_t> report() const {
    std::vector<std::uint64_t> mine{Running};
    {
      std::lock_guard lock(mutex_);
      if (error_) mine[0] = Failed;
      for (const Finished& f : finished_) {
        if (!f.done) break;
        mine.push_back(f.samples);
      }
    }
    const std::atomic<bool>* cancel = options_.cancel;
    if (mine[0] == Running && cancel != nullptr && cancel->load()) mine[0] = Cancelled;
    return mine;
  }

  // After stop_and_join(): a worker's exception, if one failed.
  void rethrow_failure() const {
    if (error_) std::rethrow_exception(error_);
  }

  std::uint64_t taken() const { return next_local_.load(); }

  // Only its demos below K count toward this rank's share of the statistics.
  detail::GenerationTally tally(std::uint64_t needed) const {
    detail::GenerationTally tally;
    for (std::uint64_t j = 0; j < finished_.size(); ++j) {
      if (rank_ + j * ranks_ >= needed) {
        tally.discard();
      } else {
        tally.keep(finished_[j].summary, finished_[j].samples);
      }
    }
    return tally;
  }

 private:
  void work(int t) {
    try {
      while (!stop_.load()) {
        const std::uint64_t j = next_local_.fetch_add(1);
        const std::uint64_t index = rank_ + j * ranks_;
        DemoResult r = generators_[std::size_t(t)].generate(options_.seed, index);
        r.demo.validate(format_, "demo " + std::to_string(index));
        record(j, r);
        // Every local index taken is finished and added, so the shard has no gaps.
        writer_.add_demo(std::size_t(j), std::move(r.demo));
      }
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = std::current_exception();
      stop_.store(true);
    }
  }

  void record(std::uint64_t j, const DemoResult& r) {
    std::lock_guard lock(mutex_);
    if (finished_.size() <= j) finished_.resize(j + 1);
    Finished& f = finished_[j];
    f.done = true;
    f.samples = r.demo.num_samples;
    f.summary.start = r.start;
    f.summary.converged = r.converged;
    f.summary.clipped_labels = r.clipped_labels;
    f.summary.noisy_frames = r.noisy_frames;
    f.summary.undetected_frames = r.undetected_frames;
  }

  std::vector<DemoGenerator>& generators_;
  const GenerationOptions& options_;
  const std::uint64_t rank_, ranks_;
  dataset::Writer& writer_;
  const dataset::ImageFormat format_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> next_local_{0};
  mutable std::mutex mutex_;  // guards finished_, error_
  std::vector<Finished> finished_;
  std::exception_ptr error_;
  std::vector<std::thread> threads_;
};

// Walks the dataset's indices while every demo is known (demo i is rank i % R's (i / R)-th):
// the pairs of the known demos, how many are known, and K (0 until they reach `target`).
struct Known {
  std::uint64_t pairs = 0, demos = 0, needed = 0;
};

Known count_known(const std::vector<std::vector<std::uint64_t>>& all, std::uint64_t R,
                  std::uint64_t target) {
  Known k;
  for (;; ++k.demos) {
    const auto& v = all[std::size_t(k.demos % R)];
    const std::uint64_t j = k.demos / R;
    if (j + 1 >= v.size()) break;
    k.pairs += v[j + 1];
    if (k.pairs >= target) {
      k.needed = k.demos + 1;
      break;
    }
  }
  return k;
}

struct Verdict {
  Status status = Running;
  std::uint64_t needed = 0;  // K once known
};

// The meetings, every progress_interval_s, until every rank knows K, or one cancelled or failed.
Verdict meet(const ShardWorkers& workers, const GenerationOptions& options,
             const ShardExchange& exchange, Clock::time_point start) {
  Verdict verdict;
  const auto interval = std::chrono::duration<double>(options.progress_interval_s);
  while (true) {
    std::this_thread::sleep_for(interval);
    const auto all = exchange.allgather(workers.report());
    for (const auto& v : all) {
      verdict.status = std::max(verdict.status, Status(v.empty() ? Failed : v[0]));
    }
    if (verdict.status != Running) return verdict;
    const Known known = count_known(all, std::uint64_t(exchange.ranks), options.pairs);
    verdict.needed = known.needed;
    if (options.on_progress) {
      options.on_progress({std::min(known.pairs, options.pairs),
                           known.needed > 0 ? known.needed : known.demos,
                           std::chrono::duration<double>(Clock::now() - start).count()});
    }
    if (verdict.needed > 0) return verdict;
  }
}

}  // namespace

ShardResult generate_shard(const std::filesystem::path& out, const GeneratorConfig& config,
                           const GenerationOptions& options, const ShardExchange& exchange) {
  config.validate();
  options.validate();
  exchange.validate();
  const Clock::time_point start = Clock::now();
  const int threads = detail::worker_threads(options);
  std::vector<DemoGenerator> generators = detail::make_generators(config, options, threads);

  ShardResult result;
  result.path = shard_path(out, exchange.rank, exchange.ranks);
  dataset::WriterConfig wc =
      detail::dataset_writer_config(config, options, generators.front().image_format());
  wc.compression_threads = 0;
  wc.max_pending_demos = 2 * threads + 2;
  std::optional<dataset::Writer> writer(std::in_place, result.path, wc);

  ShardWorkers workers(generators, options, exchange, *writer, wc.image);
  workers.start(threads);
  const Verdict verdict = meet(workers, options, exchange, start);
  workers.stop_and_join();
  workers.rethrow_failure();  // the writer's destructor removes the temporary
  if (verdict.status == Failed) {
    throw Error("seegrasp generate: another rank failed (its message is in the job's output); "
                "nothing was written to " + out.string());
  }

  result.local_demos = workers.taken();
  result.stats.threads = threads;
  if (verdict.status == Cancelled) {
    result.stats.cancelled = true;
    return result;  // the writer is destroyed unfinished: its temporary is removed
  }
  result.demos_needed = verdict.needed;
  if (result.local_demos > 0) {
    writer->finish();
  } else {
    writer.reset();
  }
  GenerationStats& s = result.stats;
  workers.tally(verdict.needed).write_to(s);
  s.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  s.pairs_per_s = s.seconds > 0 ? double(s.pairs) / s.seconds : 0.0;
  return result;
}

GenerationStats merge_shards(const std::filesystem::path& out, const GeneratorConfig& config,
                             const GenerationOptions& options,
                             const std::vector<std::filesystem::path>& shards,
                             std::uint64_t demos_needed) {
  config.validate();
  options.validate();
  if (shards.empty()) throw ConfigError("merge_shards: no shards given (expected one per rank)");
  if (demos_needed == 0) throw ConfigError("merge_shards: demos_needed = 0, expected >= 1");
  const Clock::time_point start = Clock::now();
  const std::uint64_t R = shards.size();
  dataset::ReaderOptions ro;
  ro.cache_bytes = 0;  // each image is read once
  std::vector<std::optional<dataset::Reader>> readers(shards.size());
  for (std::size_t r = 0; r < shards.size() && r < demos_needed; ++r) readers[r].emplace(shards[r], ro);
  const dataset::ImageFormat format = readers[0]->image_format();
  for (std::size_t r = 0; r < readers.size(); ++r) {
    if (readers[r] && !(readers[r]->image_format() == format)) {
      throw FormatError(shards[r].string() + ": images of another format than " +
                        shards[0].string() + "'s: not shards of one run");
    }
  }

  dataset::WriterConfig wc = detail::dataset_writer_config(config, options, format);
  // Reading (inflating) runs here; compressing again in a pool of the writer's.
  const int threads = detail::worker_threads(options);
  wc.compression_threads = threads;
  wc.max_pending_demos = 2 * threads + 2;
  dataset::Writer writer(out, wc);
  std::vector<dataset::SampleRef> refs;
  for (std::uint64_t i = 0; i < demos_needed; ++i) {
    const dataset::Reader& reader = *readers[std::size_t(i % R)];
    const auto j = static_cast<std::uint32_t>(i / R);
    const auto& demos = reader.demos();
    if (!std::any_of(demos.begin(), demos.end(), [&](const auto& d) { return d.demo == j; })) {
      throw FormatError(reader.name() + ": no demo_" + std::to_string(j) + " (demo " +
                        std::to_string(i) + " of the dataset): the shard is incomplete");
    }
    const dataset::DemoInfo& info = reader.demo(j);
    dataset::Demo d;
    d.num_samples = std::size_t(info.num_samples);
    d.ball_radius = info.ball_radius;
    d.target_image.resize(format.bytes());
    reader.read_target_image(j, d.target_image);
    refs.resize(d.num_samples);
    for (std::size_t n = 0; n < refs.size(); ++n) refs[n] = {j, static_cast<std::uint32_t>(n)};
    d.current_images.resize(d.num_samples * format.bytes());
    d.actions.resize(d.num_samples * 4);
    reader.read_samples(refs, d.current_images, d.actions);
    const std::span<const float> yaw = reader.yaw_actions(j);
    d.yaw_actions.assign(yaw.begin(), yaw.end());
    d.states = reader.read_states(j);
    writer.add_demo(std::size_t(i), std::move(d));
  }
  writer.finish();
  GenerationStats s;
  s.threads = threads;
  s.pairs = writer.samples_written();
  s.demos = writer.demos_written();
  s.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  s.pairs_per_s = s.seconds > 0 ? double(s.pairs) / s.seconds : 0.0;
  return s;
}

}  // namespace seegrasp::expert
