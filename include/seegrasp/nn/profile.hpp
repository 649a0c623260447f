#pragma once
// Where a session's time goes, stage by stage (InferenceOptions::profile,
// TrainingOptions::profile). For benchmarks and tuning, not for control loops: profiling reads
// two clocks per stage and thread.
#include <string>
#include <vector>

namespace seegrasp::nn {

struct StageTime {
  std::string stage;    // "conv2 multiply", "conv2 wait", "head layer 0", ...
  double wall_ms = 0;   // per call: wall time, mean over the threads
  double cpu_ms = 0;    // per call: this thread's CPU time, mean over the threads
  double wall_max_ms = 0;  // per call: the slowest thread's wall time
  // Per call and thread (index = OpenMP thread number): wall and CPU time. A thread whose wall
  // time exceeds its CPU time in a stage that does not wait was held off its core.
  std::vector<double> thread_wall_ms, thread_cpu_ms;
  // Per call: the floating-point operations of the stage's products, counted as direct
  // convolutions and dense products (2 per multiply-add); 0 where not counted (training only).
  double flops = 0;
};

struct SessionProfile {
  long calls = 0;  // predict() calls, or training steps, since the last reset
  int threads = 0;
  // In pass order. "... wait" stages are time at a barrier: waiting for the slowest thread
  // (load imbalance, or a thread the operating system did not run) plus the barrier itself.
  std::vector<StageTime> stages;
  double wall_ms = 0;  // per call, the whole call
};

}  // namespace seegrasp::nn
