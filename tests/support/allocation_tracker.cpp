#include "allocation_tracker.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>

#if defined(__SANITIZE_ADDRESS__)
#define SEEGRASP_TRACK_VIA_ASAN 1
#elif defined(__SANITIZE_THREAD__)
#define SEEGRASP_TRACK_NONE 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SEEGRASP_TRACK_VIA_ASAN 1
#elif __has_feature(thread_sanitizer)
#define SEEGRASP_TRACK_NONE 1
#endif
#endif
#ifndef SEEGRASP_TRACK_VIA_ASAN
#define SEEGRASP_TRACK_VIA_ASAN 0
#endif
#ifndef SEEGRASP_TRACK_NONE
#define SEEGRASP_TRACK_NONE 0
#endif

#if SEEGRASP_TRACK_VIA_ASAN && __has_include(<sanitizer/allocator_interface.h>)
#include <sanitizer/allocator_interface.h>
#elif SEEGRASP_TRACK_VIA_ASAN
// GCC's libasan exports the same interface but Debian ships its header only with clang.
extern "C" {
int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                  std::size_t),
                                              void (*free_hook)(const volatile void*));
std::size_t __sanitizer_get_allocated_size(const volatile void* p);
}
#elif !SEEGRASP_TRACK_NONE
#include <malloc.h>
#endif

// Not inlined and not static, so that a debugger can break on it.
extern "C" __attribute__((noinline)) void seegrasp_test_allocation_seen() {
  asm volatile("" ::: "memory");
}

namespace {

std::atomic<std::uint64_t> g_allocations{0};
// Signed: blocks allocated before the tracker started (by the loader, before the hooks were
// installed) may be freed later and push the count below its start.
std::atomic<std::int64_t> g_live{0};
std::atomic<std::int64_t> g_peak{0};

[[maybe_unused]] void note_allocated(std::size_t bytes) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto n = static_cast<std::int64_t>(bytes);
  const std::int64_t now = g_live.fetch_add(n, std::memory_order_relaxed) + n;
  std::int64_t peak = g_peak.load(std::memory_order_relaxed);
  while (now > peak && !g_peak.compare_exchange_weak(peak, now, std::memory_order_relaxed)) {
  }
  seegrasp_test_allocation_seen();
}

[[maybe_unused]] void note_freed(std::size_t bytes) {
  g_live.fetch_sub(static_cast<std::int64_t>(bytes), std::memory_order_relaxed);
}

}  // namespace

#if SEEGRASP_TRACK_VIA_ASAN

namespace {

void on_malloc(const volatile void*, std::size_t size) { note_allocated(size); }
void on_free(const volatile void* p) {
  // Called before ASan releases the chunk, so its size is still known.
  if (p != nullptr) note_freed(__sanitizer_get_allocated_size(const_cast<const void*>(p)));
}

// Installed before main; the counts then include only what was allocated after it, which is all
// a scope compares.
const bool g_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free) != 0;

}  // namespace

#elif !SEEGRASP_TRACK_NONE

// glibc's own entry points: interposing malloc in the executable catches the calls made by every
// shared library too. Sizes are malloc_usable_size's, the same on allocation and release.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  void* p = __libc_malloc(n);
  if (p != nullptr) note_allocated(malloc_usable_size(p));
  return p;
}
void* calloc(std::size_t n, std::size_t size) {
  void* p = __libc_calloc(n, size);
  if (p != nullptr) note_allocated(malloc_usable_size(p));
  return p;
}
void* realloc(void* old, std::size_t n) {
  const std::size_t before = old != nullptr ? malloc_usable_size(old) : 0;
  void* p = __libc_realloc(old, n);
  if (p != nullptr) {
    note_freed(before);
    note_allocated(malloc_usable_size(p));
  } else if (n == 0) {
    note_freed(before);  // realloc(p, 0) freed p
  }
  return p;
}
void* memalign(std::size_t alignment, std::size_t n) {
  void* p = __libc_memalign(alignment, n);
  if (p != nullptr) note_allocated(malloc_usable_size(p));
  return p;
}
void* aligned_alloc(std::size_t alignment, std::size_t n) { return memalign(alignment, n); }
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  void* p = memalign(alignment, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void free(void* p) {
  if (p == nullptr) return;
  note_freed(malloc_usable_size(p));
  __libc_free(p);
}
}

#endif

namespace seegrasp::test {

bool allocation_tracking_available() {
#if SEEGRASP_TRACK_NONE
  return false;
#else
#if SEEGRASP_TRACK_VIA_ASAN
  if (!g_installed) return false;
#endif
  // A call through the tracked malloc must show up in the counts.
  const std::uint64_t before = g_allocations.load();
  void* volatile p = std::malloc(4096);
  const bool seen = g_allocations.load() > before;
  std::free(p);
  return seen;
#endif
}

std::uint64_t allocation_count() { return g_allocations.load(std::memory_order_relaxed); }

std::int64_t live_heap_bytes() { return g_live.load(std::memory_order_relaxed); }

HeapPeak::HeapPeak() : start_(g_live.load(std::memory_order_relaxed)) {
  g_peak.store(start_, std::memory_order_relaxed);
}

std::uint64_t HeapPeak::growth() const {
  const std::int64_t peak = g_peak.load(std::memory_order_relaxed);
  return peak > start_ ? static_cast<std::uint64_t>(peak - start_) : 0;
}

}  // namespace seegrasp::test
