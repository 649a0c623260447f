#include "seegrasp/dataset/audit.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <limits>
#include <map>
#include <mutex>
#include <thread>

#include "seegrasp/core/error.hpp"

namespace seegrasp::dataset {
std::string fnv1a64_hex(std::string_view bytes) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ULL;
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

namespace {

// Decompresses and checks one demo; throws FormatError naming it.
void check_demo(const Reader& reader, const DemoInfo& demo, std::vector<std::uint8_t>& images,
                std::vector<SampleRef>& refs, const std::function<void(std::uint64_t)>& advance) {
  const std::size_t image_bytes = reader.image_format().bytes();
  const std::size_t batch = images.size() / image_bytes;
  reader.read_target_image(demo.demo, std::span(images.data(), image_bytes));
  for (std::uint64_t first = 0; first < demo.num_samples; first += batch) {
    const auto count =
        static_cast<std::size_t>(std::min<std::uint64_t>(batch, demo.num_samples - first));
    refs.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      refs[i] = SampleRef{demo.demo, static_cast<std::uint32_t>(first + i)};
    }
    reader.read_samples(refs, std::span(images.data(), count * image_bytes), {});
    advance(count);
  }
  reader.read_states(demo.demo);  // checked as it is read: finite, time not decreasing
}

// Images and states, in parallel: workers take demos in index order; after a failure no demo
// beyond the failing one is started, and the lowest failing demo is reported, so the error does
// not depend on the thread count.
class DemoChecks {
 public:
  DemoChecks(const Reader& reader, const AuditOptions& options)
      : reader_(reader), options_(options), demos_(reader.demos()), first_failure_(demos_.size()) {}

  // Throws the lowest failing demo's error.
  void run(std::size_t threads) {
    std::vector<std::thread> pool;
    for (std::size_t t = 1; t < threads; ++t) pool.emplace_back([this] { work(); });
    work();
    for (auto& t : pool) t.join();
    if (!failures_.empty()) std::rethrow_exception(failures_.begin()->second);
  }

 private:
  void work() {
    // About 8 MB of images at a time (fewer when no demo is that long): every chunk
    // decompressed, memory stays small.
    const std::size_t image_bytes = reader_.image_format().bytes();
    std::uint64_t longest = 1;
    for (const DemoInfo& d : demos_) longest = std::max(longest, d.num_samples);
    const std::size_t batch = static_cast<std::size_t>(std::min<std::uint64_t>(
        longest, std::max<std::size_t>(1, (std::size_t{8} << 20) / image_bytes)));
    std::vector<std::uint8_t> images(batch * image_bytes);
    std::vector<SampleRef> refs;
    const std::uint64_t total = reader_.total_samples();
    for (std::size_t d; (d = next_.fetch_add(1)) < demos_.size();) {
      if (d > first_failure_.load()) break;
      try {
        check_demo(reader_, demos_[d], images, refs, [&](std::uint64_t count) {
          std::lock_guard<std::mutex> lock(mutex_);
          done_ += count;
          if (options_.progress) options_.progress(done_, total);
        });
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        failures_.emplace(d, std::current_exception());
        std::size_t seen = first_failure_.load();
        while (d < seen && !first_failure_.compare_exchange_weak(seen, d)) {
        }
      }
    }
  }

  const Reader& reader_;
  const AuditOptions& options_;
  const std::vector<DemoInfo>& demos_;
  std::atomic<std::size_t> next_{0};
  std::atomic<std::size_t> first_failure_;
  std::mutex mutex_;  // guards failures_, done_ and the progress callback
  std::map<std::size_t, std::exception_ptr> failures_;
  std::uint64_t done_ = 0;
};

// Label statistics, serially in file order so the mean's rounding is always the same.
void add_label_statistics(const Reader& reader, DatasetAudit& report) {
  report.ball_radius_min = std::numeric_limits<double>::infinity();
  report.samples_per_demo_min = std::numeric_limits<std::uint64_t>::max();
  std::array<double, kActionDim> sum{};
  for (std::size_t a = 0; a < kActionDim; ++a) {
    report.actions[a].name = reader.action_names()[a];
    report.actions[a].min = std::numeric_limits<double>::infinity();
    report.actions[a].max = -std::numeric_limits<double>::infinity();
    report.actions[a].limit_min = reader.action_min()[a];
    report.actions[a].limit_max = reader.action_max()[a];
  }
  for (const DemoInfo& demo : reader.demos()) {
    report.ball_radius_min = std::min(report.ball_radius_min, demo.ball_radius);
    report.ball_radius_max = std::max(report.ball_radius_max, demo.ball_radius);
    report.samples_per_demo_min = std::min(report.samples_per_demo_min, demo.num_samples);
    report.samples_per_demo_max = std::max(report.samples_per_demo_max, demo.num_samples);
    const std::span<const float> labels = reader.actions(demo.demo);
    for (std::size_t i = 0; i < labels.size(); ++i) {
      ActionStats& s = report.actions[i % kActionDim];
      s.min = std::min<double>(s.min, labels[i]);
      s.max = std::max<double>(s.max, labels[i]);
      sum[i % kActionDim] += labels[i];
    }
  }
  const std::uint64_t total = reader.total_samples();
  for (std::size_t a = 0; a < kActionDim; ++a) {
    report.actions[a].mean = total > 0 ? sum[a] / static_cast<double>(total) : 0.0;
  }
}

}  // namespace

DatasetAudit audit_dataset(const Reader& reader, const AuditOptions& options) {
  if (options.threads < 0) {
    throw ConfigError("AuditOptions.threads = " + std::to_string(options.threads) +
                      ": expected >= 0");
  }
  std::size_t threads = options.threads > 0 ? static_cast<std::size_t>(options.threads)
                                            : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min(threads, reader.demos().size());
  DemoChecks(reader, options).run(threads);

  DatasetAudit report;
  report.demos = reader.demos().size();
  report.samples = reader.total_samples();
  report.image = reader.image_format();
  report.storage = reader.storage_summary();
  report.without_checksum = reader.datasets_without_checksum();
  report.env_args_bytes = reader.env_args().size();
  report.env_args_digest = fnv1a64_hex(reader.env_args());
  add_label_statistics(reader, report);
  for (const std::string& name : reader.split_names()) {
    SplitStats s;
    s.name = name;
    for (const std::uint32_t d : reader.split(name)) {
      ++s.demos;
      s.samples += reader.demo(d).num_samples;
    }
    report.splits.push_back(s);
  }
  return report;
}

}  // namespace seegrasp::dataset
