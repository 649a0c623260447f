#pragma once
// The one allocation tracker of the test suite: it counts the process's heap allocations (calls)
// and its live heap (bytes), so that a test can assert that a hot path allocates nothing
// (AllocationScope) or that a loader refuses a file claiming gigabytes before allocating them
// (HeapPeak).
//
// How: without sanitizers the malloc family is interposed (glibc's __libc_* entry points; sizes
// from malloc_usable_size), which sees every shared library's allocations too (libhdf5, OpenCV,
// Eigen, OpenMP, libstdc++'s operator new). Under AddressSanitizer, which owns malloc, its
// allocation hooks do the same. Under ThreadSanitizer nothing is tracked:
// allocation_tracking_available() is false and tests skip.
//
// Link seegrasp_test_support into the test executable (tests/support/CMakeLists.txt); nothing
// else in the executable may define malloc or operator new. To find an allocation in a debugger:
// break on seegrasp_test_allocation_seen.
#include <cstdint>

extern "C" void seegrasp_test_allocation_seen();  // called for every allocation tracked

namespace seegrasp::test {

// Whether allocations are seen in this build (a malloc made now shows up in the counts).
bool allocation_tracking_available();

// Allocations (malloc, calloc, realloc, memalign, aligned_alloc, posix_memalign, and operator
// new through them) made by the whole process, all threads, since it started.
std::uint64_t allocation_count();

// Live heap bytes of the whole process counted since the tracker started; blocks from before it
// that are freed later make it smaller (it may go negative).
std::int64_t live_heap_bytes();

// Allocations made between construction and count().
class AllocationScope {
 public:
  AllocationScope() : start_(allocation_count()) {}
  std::uint64_t count() const { return allocation_count() - start_; }

 private:
  std::uint64_t start_;
};

// The peak of live heap bytes above their level at construction, over the scope's lifetime so
// far. Only one HeapPeak may be active at a time (the peak is process-wide).
class HeapPeak {
 public:
  HeapPeak();
  std::uint64_t growth() const;

 private:
  std::int64_t start_;
};

}  // namespace seegrasp::test
