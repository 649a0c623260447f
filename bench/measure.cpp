#include "measure.hpp"

#include <dirent.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>

namespace seegrasp::bench {
namespace {

double wall_ms_now() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

// "<cpu ns> <run-queue wait ns> <timeslices>" of one thread; false if unreadable.
bool read_schedstat(int tid, long long& cpu_ns, long long& wait_ns) {
  char path[64];
  std::snprintf(path, sizeof path, "/proc/self/task/%d/schedstat", tid);
  std::FILE* f = std::fopen(path, "r");
  if (f == nullptr) return false;
  const bool ok = std::fscanf(f, "%lld %lld", &cpu_ns, &wait_ns) == 2;
  std::fclose(f);
  return ok;
}

std::vector<int> thread_ids() {
  std::vector<int> out;
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr) return out;
  while (const dirent* entry = readdir(dir)) {
    const int tid = std::atoi(entry->d_name);
    if (tid > 0) out.push_back(tid);
  }
  closedir(dir);
  return out;
}

}  // namespace

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - double(lo)) * (v[hi] - v[lo]);
}

double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double load_average() {
  std::ifstream in("/proc/loadavg");
  double one = -1;
  in >> one;
  return one;
}

void RunQueueProbe::start() {
  threads_.clear();
  for (const int tid : thread_ids()) {
    Thread t{tid, 0, 0};
    if (read_schedstat(tid, t.cpu_ns, t.wait_ns)) threads_.push_back(t);
  }
  wall0_ = wall_ms_now();
}

RunQueueProbe::Interval RunQueueProbe::stop() const {
  Interval out;
  out.wall_ms = wall_ms_now() - wall0_;
  for (const Thread& t : threads_) {
    long long cpu = 0, wait = 0;
    if (!read_schedstat(t.tid, cpu, wait)) continue;  // the thread ended
    out.max_wait_ms = std::max(out.max_wait_ms, 1e-6 * double(wait - t.wait_ns));
    if (cpu > t.cpu_ns) out.thread_cpu_ms.push_back(1e-6 * double(cpu - t.cpu_ns));
  }
  std::sort(out.thread_cpu_ms.rbegin(), out.thread_cpu_ms.rend());
  return out;
}

bool RunQueueProbe::available() {
  std::FILE* f = std::fopen("/proc/self/schedstat", "r");
  if (f == nullptr) return false;
  std::fclose(f);
  return true;
}

bool contended(const RunQueueProbe::Interval& interval) {
  return interval.max_wait_ms > std::max(0.05, kContendedWaitShare * interval.wall_ms);
}

Samples repeat_until_clean(const std::function<void()>& run, int wanted, int max_samples) {
  Samples s;
  s.wanted = wanted;
  RunQueueProbe probe;
  while (int(s.clean_ms.size()) < wanted && int(s.all_ms.size()) < max_samples) {
    probe.start();
    const double t0 = wall_ms_now();
    run();
    const double ms = wall_ms_now() - t0;
    const RunQueueProbe::Interval interval = probe.stop();
    double cpu = 0;
    for (double c : interval.thread_cpu_ms) cpu += c;
    s.all_ms.push_back(ms);
    s.wait_ms.push_back(interval.max_wait_ms);
    s.cpu_ms.push_back(cpu);
    if (!contended(interval)) s.clean_ms.push_back(ms);
  }
  return s;
}

nlohmann::json Samples::describe() const {
  double worst_wait = 0, wait_sum = 0;
  for (double w : wait_ms) {
    worst_wait = std::max(worst_wait, w);
    wait_sum += w;
  }
  return {{"samples", all_ms.size()},
          {"clean", clean_ms.size()},
          {"wanted", wanted},
          {"contended", contended()},
          {"max_wait_ms", worst_wait},
          {"mean_wait_ms", wait_ms.empty() ? 0.0 : wait_sum / double(wait_ms.size())},
          {"median_cpu_ms", percentile(cpu_ms, 0.5)}};
}

}  // namespace seegrasp::bench
