#pragma once
// Measuring helpers shared by the Google Benchmark programs and `seegrasp bench`.
//
// Contention: on a shared machine another process may hold a core while a figure is taken. The
// kernel counts, per thread, the time it was runnable but waiting for a core
// (/proc/self/task/*/schedstat, "run-queue wait"): a sample during which any thread of this
// process waited more than a small share of the sample's wall time was taken under contention.
// repeat_until_clean() repeats such samples and says how many were clean.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace seegrasp::bench {

// q in [0, 1], linear interpolation between the sorted values; 0 for no values.
double percentile(std::vector<double> values, double q);
// CPU seconds of the whole process so far (all threads). On a shared machine a steadier measure
// of work than wall time (with 1 thread it is the work itself; with more it also counts time
// spent spinning at barriers).
double process_cpu_s();
// CPU seconds of the calling thread so far: what a dedicated core would take.
double thread_cpu_s();
// The 1-minute load average now (-1 if unknown): every report states the load it ran under.
double load_average();

// Scheduler statistics of every thread of this process over an interval.
class RunQueueProbe {
 public:
  // Lists the process's threads and reads their counters (call again to restart).
  void start();
  // Since start(): the largest run-queue wait of any thread (ms: time it was runnable while
  // another task held its core) and the CPU time of each thread that ran (ms, busiest first).
  struct Interval {
    double wall_ms = 0;
    double max_wait_ms = 0;
    std::vector<double> thread_cpu_ms;
  };
  Interval stop() const;
  // Whether the kernel offers the counters (CONFIG_SCHED_INFO); without them nothing is marked.
  static bool available();

 private:
  struct Thread {
    int tid;
    long long cpu_ns, wait_ns;
  };
  std::vector<Thread> threads_;
  double wall0_ = 0;
};

// A sample is contended when some thread waited for a core longer than this share of its wall
// time (and at least 0.05 ms: scheduler ticks on an otherwise idle core stay below).
inline constexpr double kContendedWaitShare = 0.02;
bool contended(const RunQueueProbe::Interval& interval);

// Samples of `run()` (wall ms each) until `wanted` clean ones or `max_samples` in all.
struct Samples {
  std::vector<double> clean_ms;  // uncontended samples, in order
  std::vector<double> all_ms;    // every sample
  std::vector<double> wait_ms;   // each sample's largest run-queue wait
  std::vector<double> cpu_ms;    // each sample's CPU time summed over the threads
  int wanted = 0;
  bool contended() const { return int(clean_ms.size()) < wanted; }
  // The clean samples when there are enough, else every sample (and contended() says so).
  const std::vector<double>& figure_ms() const { return contended() ? all_ms : clean_ms; }
  // {"samples", "clean", "contended", "max_wait_ms", ...} for the JSON report.
  nlohmann::json describe() const;
};
Samples repeat_until_clean(const std::function<void()>& run, int wanted, int max_samples);

}  // namespace seegrasp::bench
