#include "profiler.hpp"

#include <time.h>

#include <algorithm>

namespace seegrasp::nn::detail {
namespace {

double seconds(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

}  // namespace

Profiler::Profiler(int threads, std::vector<std::string> stages)
    : threads_(threads),
      stages_(std::move(stages)),
      wall_(std::size_t(threads) * stages_.size(), 0.0),
      cpu_(std::size_t(threads) * stages_.size(), 0.0),
      flops_(stages_.size(), 0.0) {}

Profiler::Clock::Clock(Profiler* profiler, int thread) : profiler_(profiler), thread_(thread) {
  if (profiler_ == nullptr) return;
  wall_ = seconds(CLOCK_MONOTONIC);
  cpu_ = seconds(CLOCK_THREAD_CPUTIME_ID);
}

void Profiler::Clock::lap(int stage) {
  if (profiler_ == nullptr) return;
  const double wall = seconds(CLOCK_MONOTONIC), cpu = seconds(CLOCK_THREAD_CPUTIME_ID);
  const std::size_t at = std::size_t(thread_) * profiler_->stages_.size() + stage;
  profiler_->wall_[at] += wall - wall_;
  profiler_->cpu_[at] += cpu - cpu_;
  wall_ = wall;
  cpu_ = cpu;
}

void Profiler::Clock::lap_team(int stage) {
  if (profiler_ == nullptr) return;
  const double wall = seconds(CLOCK_MONOTONIC), cpu = seconds(CLOCK_THREAD_CPUTIME_ID);
  const std::size_t stages = profiler_->stages_.size();
  for (int t = 0; t < profiler_->threads_; ++t) {
    profiler_->wall_[std::size_t(t) * stages + stage] += wall - wall_;
    profiler_->cpu_[std::size_t(t) * stages + stage] += cpu - cpu_;
  }
  wall_ = wall;
  cpu_ = cpu;
}

void Profiler::add_flops(int stage, double flops) { flops_[stage] += flops; }

void Profiler::begin_call() { call_start_ = seconds(CLOCK_MONOTONIC); }

void Profiler::end_call() {
  call_wall_ += seconds(CLOCK_MONOTONIC) - call_start_;
  ++calls_;
}

void Profiler::reset() {
  std::fill(wall_.begin(), wall_.end(), 0.0);
  std::fill(cpu_.begin(), cpu_.end(), 0.0);
  std::fill(flops_.begin(), flops_.end(), 0.0);
  calls_ = 0;
  call_wall_ = 0;
}

SessionProfile Profiler::report() const {
  SessionProfile p;
  p.calls = calls_;
  p.threads = threads_;
  const double per_call = calls_ > 0 ? 1e3 / double(calls_) : 0.0;
  p.wall_ms = call_wall_ * per_call;
  for (std::size_t s = 0; s < stages_.size(); ++s) {
    StageTime row;
    row.stage = stages_[s];
    row.flops = flops_[s] * per_call * 1e-3;
    for (int t = 0; t < threads_; ++t) {
      const std::size_t at = std::size_t(t) * stages_.size() + s;
      row.wall_ms += wall_[at] * per_call / threads_;
      row.cpu_ms += cpu_[at] * per_call / threads_;
      row.wall_max_ms = std::max(row.wall_max_ms, wall_[at] * per_call);
      row.thread_wall_ms.push_back(wall_[at] * per_call);
      row.thread_cpu_ms.push_back(cpu_[at] * per_call);
    }
    p.stages.push_back(row);
  }
  return p;
}

}  // namespace seegrasp::nn::detail
