#pragma once
// Measuring helpers shared by the Google Benchmark programs and `seegrasp bench`.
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

}  // namespace seegrasp::bench
