#pragma once
// Per-thread, per-stage time accumulators behind SessionProfile. A null Profiler* disables
// everything at the cost of one branch per stage. Internal to the nn module.
#include <string>
#include <vector>

#include "seegrasp/nn/profile.hpp"

namespace seegrasp::nn::detail {

class Profiler {
 public:
  Profiler(int threads, std::vector<std::string> stages);

  // A thread's stopwatch: lap(stage) adds the time since the previous lap (or since it was
  // made) to `stage`. Made and used by one thread; allocates nothing.
  class Clock {
   public:
    Clock(Profiler* profiler, int thread);
    void lap(int stage);
    // The same, but the time counts for every thread of the team: for a stage the calling
    // thread times around a whole parallel loop (its CPU time stands for each thread's).
    void lap_team(int stage);

   private:
    Profiler* profiler_;
    int thread_;
    double wall_ = 0, cpu_ = 0;
  };

  // Adds `flops` to the stage's count for this call, by the calling thread outside the team.
  void add_flops(int stage, double flops);
  // Whole-call timing, by the calling thread outside the team.
  void begin_call();
  void end_call();
  void reset();
  SessionProfile report() const;
  int stage_count() const { return static_cast<int>(stages_.size()); }

 private:
  int threads_;
  std::vector<std::string> stages_;
  std::vector<double> wall_, cpu_;  // [thread][stage]
  std::vector<double> flops_;       // [stage]
  long calls_ = 0;
  double call_wall_ = 0, call_start_ = 0;
};

}  // namespace seegrasp::nn::detail
