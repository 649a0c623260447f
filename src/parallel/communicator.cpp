#include "seegrasp/parallel/communicator.hpp"

#include <mpi.h>

#include <cstdlib>
#include <limits>
#include <string>

#include "seegrasp/core/error.hpp"

namespace seegrasp::parallel {
namespace {

void check(int rc, const char* call) {
  if (rc == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING] = {};
  int length = 0;
  MPI_Error_string(rc, text, &length);
  throw Error(std::string(call) + " failed: " + std::string(text, std::size_t(length)));
}

// MPI counts are ints: larger spans go in pieces (the gradient reducer's buckets are far smaller).
template <typename T>
void allreduce(std::span<T> values, MPI_Datatype type, MPI_Op op) {
  constexpr std::size_t kMax = std::size_t(std::numeric_limits<int>::max());
  for (std::size_t at = 0; at < values.size(); at += kMax) {
    const std::size_t n = std::min(kMax, values.size() - at);
    check(MPI_Allreduce(MPI_IN_PLACE, values.data() + at, int(n), type, op, MPI_COMM_WORLD),
          "MPI_Allreduce");
  }
}

}  // namespace

Communicator::Communicator() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised != 0) throw Error("parallel::Communicator: MPI was initialised already");
  int provided = 0;
  // Funneled: only the main thread calls MPI; the loader, generator workers and OpenMP never do.
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw Error("parallel::Communicator: this MPI library does not support MPI_THREAD_FUNNELED");
  }
  // Errors come back as return codes (turned into exceptions above), not as aborts inside MPI.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(MPI_COMM_WORLD, &ranks_), "MPI_Comm_size");
  MPI_Comm local = MPI_COMM_NULL;
  check(MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &local),
        "MPI_Comm_split_type");
  MPI_Comm_rank(local, &local_rank_);
  MPI_Comm_size(local, &local_ranks_);
  MPI_Comm_free(&local);
}

Communicator::~Communicator() { MPI_Finalize(); }

void Communicator::barrier() { check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier"); }

void Communicator::sum(std::span<float> values) { allreduce(values, MPI_FLOAT, MPI_SUM); }
void Communicator::sum(std::span<double> values) { allreduce(values, MPI_DOUBLE, MPI_SUM); }
void Communicator::sum(std::span<std::uint64_t> values) {
  allreduce(values, MPI_UINT64_T, MPI_SUM);
}
void Communicator::max(std::span<std::uint64_t> values) {
  allreduce(values, MPI_UINT64_T, MPI_MAX);
}

std::vector<std::vector<std::uint64_t>> Communicator::allgather(
    const std::vector<std::uint64_t>& mine) {
  if (mine.size() > std::size_t(std::numeric_limits<int>::max())) {
    throw Error("parallel::Communicator::allgather: " + std::to_string(mine.size()) +
                " values, expected at most 2^31 - 1");
  }
  const int count = int(mine.size());
  const auto n_ranks = static_cast<std::size_t>(ranks_);
  std::vector<int> counts(n_ranks), offsets(n_ranks);
  check(MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD),
        "MPI_Allgather");
  long long total = 0;
  for (int r = 0; r < ranks_; ++r) {
    offsets[std::size_t(r)] = int(total);
    total += counts[std::size_t(r)];
  }
  if (total > std::numeric_limits<int>::max()) {
    throw Error("parallel::Communicator::allgather: " + std::to_string(total) +
                " values over all ranks, expected at most 2^31 - 1");
  }
  std::vector<std::uint64_t> flat(static_cast<std::size_t>(total));
  check(MPI_Allgatherv(mine.data(), count, MPI_UINT64_T, flat.data(), counts.data(),
                       offsets.data(), MPI_UINT64_T, MPI_COMM_WORLD),
        "MPI_Allgatherv");
  std::vector<std::vector<std::uint64_t>> out(n_ranks);
  for (int r = 0; r < ranks_; ++r) {
    const auto* begin = flat.data() + offsets[std::size_t(r)];
    out[std::size_t(r)].assign(begin, begin + counts[std::size_t(r)]);
  }
  return out;
}

void Communicator::abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);  // MPI_Abort does not return; this keeps [[noreturn]] honest
}

}  // namespace seegrasp::parallel
