#include "heap_peak.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>

#if defined(__SANITIZE_ADDRESS__)
#define SEEGRASP_HEAP_VIA_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SEEGRASP_HEAP_VIA_ASAN 1
#endif
#endif
#ifndef SEEGRASP_HEAP_VIA_ASAN
#define SEEGRASP_HEAP_VIA_ASAN 0
#endif

#if SEEGRASP_HEAP_VIA_ASAN && __has_include(<sanitizer/allocator_interface.h>)
#include <sanitizer/allocator_interface.h>
#elif SEEGRASP_HEAP_VIA_ASAN
// GCC's libasan exports the same interface but Debian ships its header only with clang.
extern "C" {
int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                  std::size_t),
                                              void (*free_hook)(const volatile void*));
std::size_t __sanitizer_get_allocated_size(const volatile void* p);
}
#else
#include <malloc.h>
#endif

namespace {

// Signed: blocks allocated before the tracker started (by the loader, before the hooks were
// installed) may be freed later and push the count below its start.
std::atomic<std::int64_t> g_live{0};
std::atomic<std::int64_t> g_peak{0};

void note_allocated(std::size_t bytes) {
  const auto n = static_cast<std::int64_t>(bytes);
  const std::int64_t now = g_live.fetch_add(n, std::memory_order_relaxed) + n;
  std::int64_t peak = g_peak.load(std::memory_order_relaxed);
  while (now > peak && !g_peak.compare_exchange_weak(peak, now, std::memory_order_relaxed)) {
  }
}

void note_freed(std::size_t bytes) {
  g_live.fetch_sub(static_cast<std::int64_t>(bytes), std::memory_order_relaxed);
}

}  // namespace

#if SEEGRASP_HEAP_VIA_ASAN

namespace {

void on_malloc(const volatile void*, std::size_t size) { note_allocated(size); }
void on_free(const volatile void* p) {
  // Called before ASan releases the chunk, so its size is still known.
  if (p != nullptr) note_freed(__sanitizer_get_allocated_size(const_cast<const void*>(p)));
}

// Installed before main; the live count then includes only what was allocated after it, which is
// all a HeapPeak compares.
const bool g_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free) != 0;

}  // namespace

namespace seegrasp::test {
bool heap_tracking_available() { return g_installed; }
}  // namespace seegrasp::test

#else

// glibc's own entry points. Sizes are malloc_usable_size's, the same on allocation and release.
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

namespace seegrasp::test {
bool heap_tracking_available() {
  // A call through the interposed malloc must show up in the count.
  const std::int64_t before = g_live.load();
  void* volatile p = std::malloc(4096);
  const bool seen = g_live.load() >= before + 4096 || g_peak.load() >= before + 4096;
  std::free(p);
  return seen;
}
}  // namespace seegrasp::test

#endif

namespace seegrasp::test {

std::int64_t live_heap_bytes() { return g_live.load(std::memory_order_relaxed); }

HeapPeak::HeapPeak() : start_(g_live.load(std::memory_order_relaxed)) {
  g_peak.store(start_, std::memory_order_relaxed);
}

std::uint64_t HeapPeak::growth() const {
  const std::int64_t peak = g_peak.load(std::memory_order_relaxed);
  return peak > start_ ? static_cast<std::uint64_t>(peak - start_) : 0;
}

}  // namespace seegrasp::test
