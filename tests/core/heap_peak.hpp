#pragma once
// Measures how far the process's live heap grows during a scope, so the bounded-resource tests
// can assert that a loader refuses a file that claims gigabytes *before* allocating them.
//
// Without sanitizers the malloc family is interposed (glibc's __libc_* entry points, sizes from
// malloc_usable_size), which sees every shared library's allocations too (libhdf5, OpenCV,
// libstdc++'s operator new). Under AddressSanitizer, which owns malloc, ASan's allocation hooks
// do the same. Link heap_peak.cpp into a test executable that does not also link
// tests/vision/alloc_counter.cpp (both define malloc).
#include <cstdint>

namespace seegrasp::test {

// Whether allocations are being seen in this build (false would make every growth 0).
bool heap_tracking_available();

// Live heap bytes of the whole process (all threads) counted since the tracker started; blocks
// from before it that are freed later make it smaller (it may go negative).
std::int64_t live_heap_bytes();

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
