#pragma once
// Counts heap allocations made by this process (malloc family and operator new), so tests can
// assert that a hot path allocates nothing. The counting malloc is compiled in only without
// sanitizers (ASan owns malloc then); `alloc_counting_available()` says whether it is active.
#include <cstdint>

namespace seegrasp::test {

bool alloc_counting_available();
std::uint64_t allocation_count();

// Allocations made between construction and `count()`.
class AllocationScope {
 public:
  AllocationScope() : start_(allocation_count()) {}
  std::uint64_t count() const { return allocation_count() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace seegrasp::test
