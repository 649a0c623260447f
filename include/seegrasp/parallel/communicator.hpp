#pragma once
// MPI behind a small C++ interface (docs/scaling.md): what `mpirun -np N seegrasp train`
// and `... generate` need and nothing else. No MPI type appears here, so code that includes this
// header compiles without mpi.h; only seegrasp::parallel links MPI.
//
//   parallel::Communicator world;         // MPI_Init_thread (funneled) ... MPI_Finalize
//   world.sum(std::span<double>(...));     // MPI_Allreduce(MPI_SUM) in place
//   parallel::GradientReducer reduce(world);
//   reduce.sum(gradients);                 // every tensor summed over the ranks, in buckets
//
// Threading: MPI is initialised with MPI_THREAD_FUNNELED: call every member from the thread that
// constructed the Communicator (worker threads and OpenMP teams never call MPI).
// Errors: an MPI call that fails throws seegrasp::Error naming the call and MPI's message.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace seegrasp::parallel {

class Communicator {
 public:
  // Initialises MPI (once per process). Throws Error if MPI cannot start or if it was started
  // before by someone else.
  Communicator();
  // MPI_Finalize. A process that leaves with an exception on some ranks only should call
  // abort() instead: the other ranks may wait in a collective forever.
  ~Communicator();
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

  int rank() const { return rank_; }
  int ranks() const { return ranks_; }
  // Ranks on this machine (MPI_COMM_TYPE_SHARED) and this rank's index among them.
  int local_ranks() const { return local_ranks_; }
  int local_rank() const { return local_rank_; }

  void barrier();
  // Element-wise sums over all ranks, in place; every rank gets the same values.
  void sum(std::span<float> values);
  void sum(std::span<double> values);
  void sum(std::span<std::uint64_t> values);
  // Element-wise maximum over all ranks, in place.
  void max(std::span<std::uint64_t> values);
  // Every rank's `mine` (lengths may differ), indexed by rank, on every rank.
  std::vector<std::vector<std::uint64_t>> allgather(const std::vector<std::uint64_t>& mine);
  // Ends every rank of the job with `code` (MPI_Abort). For an error only this rank saw.
  [[noreturn]] void abort(int code);

 private:
  int rank_ = 0, ranks_ = 1, local_rank_ = 0, local_ranks_ = 1;
};

}  // namespace seegrasp::parallel
