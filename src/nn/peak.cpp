// measure_peak_flops(): the kernels' own multiply-add loop, timed on every thread at once. The
// training profile compares its stages' GFLOP/s with this figure, so both come from one build
// and one machine.
#include <omp.h>
#include <time.h>

#include <algorithm>
#include <vector>

#include "kernel_table.hpp"
#include "seegrasp/nn/kernels.hpp"
#include "seegrasp/nn/threads.hpp"

namespace seegrasp::nn {
namespace {

double clock_s(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Rates {
  double per_cpu = 0;  // sum over threads of flops / thread CPU second
  double wall = 0;     // all flops / wall second
  bool contended = false;
};

// Runs `loop(iterations)` on `threads` threads at once; flops_per_iteration per thread.
Rates time_loop(float (*loop)(long), double flops_per_iteration, int threads, double seconds) {
  // Calibrate on one thread: about 1/20 of the time asked for, then scale.
  long iterations = 1 << 14;
  for (;;) {
    const double start = clock_s(CLOCK_THREAD_CPUTIME_ID);
    volatile float sink = loop(iterations);
    (void)sink;
    const double took = clock_s(CLOCK_THREAD_CPUTIME_ID) - start;
    if (took > seconds / 20 || iterations > (1L << 40)) {
      iterations = std::max(1L, static_cast<long>(double(iterations) * seconds / took));
      break;
    }
    iterations *= 4;
  }
  std::vector<double> cpu(threads, 0.0);
  std::vector<float> sinks(threads, 0.0f);
  const double wall0 = clock_s(CLOCK_MONOTONIC);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const double start = clock_s(CLOCK_THREAD_CPUTIME_ID);
    sinks[t] = loop(iterations);
    cpu[t] = clock_s(CLOCK_THREAD_CPUTIME_ID) - start;
  }
  const double wall = clock_s(CLOCK_MONOTONIC) - wall0;
  Rates r;
  const double flops = flops_per_iteration * double(iterations);
  for (double c : cpu) r.per_cpu += flops / std::max(c, 1e-9) / 1e9;
  r.wall = flops * threads / std::max(wall, 1e-9) / 1e9;
  r.contended = wall > 1.1 * *std::max_element(cpu.begin(), cpu.end());
  volatile float keep = sinks[0];
  (void)keep;
  return r;
}

}  // namespace

PeakFlops measure_peak_flops(int threads, double seconds) {
  PeakFlops out;
  out.threads = threads > 0 ? threads : default_threads();
  const detail::KernelTable& k = detail::active_kernels();
  const double per_instruction = double(k.peak_chains) * k.lanes;
  const Rates fp32 = time_loop(k.fma_peak, 2 * per_instruction, out.threads, seconds);
  out.fp32_gflops = fp32.per_cpu;
  out.fp32_wall_gflops = fp32.wall;
  out.contended = fp32.contended;
  if (k.bf16_peak != nullptr) {
    const Rates bf16 = time_loop(k.bf16_peak, 4 * per_instruction, out.threads, seconds);
    out.bf16_gflops = bf16.per_cpu;
    out.bf16_wall_gflops = bf16.wall;
    out.contended = out.contended || bf16.contended;
  }
  return out;
}

}  // namespace seegrasp::nn
