#pragma once
// How `seegrasp train` and `seegrasp generate` learn that mpirun started them (docs/scaling.md). Compiled with or without MPI: a build without it must refuse to run as N
// unrelated copies that would each write the same files.
#include <sched.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <thread>

#include "seegrasp/core/error.hpp"

namespace seegrasp::cli {

// The job's size as the launcher's environment gives it (Open MPI's mpirun, MPICH's hydra, MVAPICH),
// 1 when none is set. Read before MPI is initialised, so that a single process never starts MPI.
inline int launcher_ranks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "MV2_COMM_WORLD_SIZE"}) {
    if (const char* v = std::getenv(name); v != nullptr && *v != '\0') {
      const int n = std::atoi(v);
      if (n > 0) return n;
    }
  }
  return 1;
}

// This process's rank as the launcher's environment gives it, 0 when none is set.
inline int launcher_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "MV2_COMM_WORLD_RANK"}) {
    if (const char* v = std::getenv(name); v != nullptr && *v != '\0') return std::atoi(v);
  }
  return 0;
}

// Without SEEGRASP_WITH_MPI: an error instead of N processes writing the same --out.
inline void refuse_mpi_launch(const char* command) {
  const int n = launcher_ranks();
  if (n <= 1) return;
  throw ConfigError(std::string("seegrasp ") + command + " was started as " + std::to_string(n) +
                    " ranks (mpirun), but this build has no MPI (SEEGRASP_WITH_MPI=OFF or no "
                    "libopenmpi-dev at configure time): every rank would run the whole job and "
                    "write the same files. Run it without mpirun, or install libopenmpi-dev "
                    "(tools/install_deps.sh build) and reconfigure with -DSEEGRASP_WITH_MPI=ON");
}

// Compute threads of one rank for `--threads requested` (0 = automatic): the cores this rank may
// run on (its affinity mask: mpirun binds each rank to a core or a socket), shared with the
// other ranks on this machine when they all may use every core (--bind-to none). OMP_NUM_THREADS
// wins when set (0 is returned, which OpenMP resolves from it).
inline int threads_per_rank(int requested, int local_ranks) {
  if (requested > 0) return requested;
  if (const char* v = std::getenv("OMP_NUM_THREADS"); v != nullptr && std::atoi(v) > 0) {
    return std::atoi(v);
  }
  const int hardware = std::max(1, int(std::thread::hardware_concurrency()));
  int mine = hardware;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) mine = std::max(1, CPU_COUNT(&set));
  return std::max(1, std::min(mine, hardware / std::max(1, local_ranks)));
}

}  // namespace seegrasp::cli
