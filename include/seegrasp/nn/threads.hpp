#pragma once
// Thread counts of the nn sessions (OpenMP inside; callers never need OpenMP themselves).

namespace seegrasp::nn {

// What `threads = 0` means in InferenceOptions, TrainingOptions and the optimisers:
// omp_get_max_threads() (OMP_NUM_THREADS if set, else the number of cores).
int default_threads();

}  // namespace seegrasp::nn
