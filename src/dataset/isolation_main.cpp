// seegrasp-dataset-check: the program dataset::Reader starts to open an untrusted dataset before
// the caller's process does (ReaderOptions::isolate, isolation.hpp). It reports through
// core/helper_process.hpp's record on its standard output; a crash or hang of libhdf5 ends it
// instead of the caller.
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "isolation.hpp"
#include "seegrasp/core/helper_process.hpp"

namespace {

std::string read_standard_input() {
  std::string bytes;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(STDIN_FILENO, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return bytes;
    bytes.append(buffer, static_cast<std::size_t>(n));
  }
}

// Memory. A few bytes of a hostile file can make libhdf5 allocate without end: a 46 KB fuzz
// finding grew this process to 24 GB in 87 s until the kernel's OOM killer stopped it (which on
// a shared machine may pick another process). The address space is capped at 1 GiB plus twice
// the file's size: malloc then fails, libhdf5 reports an error or crashes, and either way the
// caller refuses the file. The sanitizers' shadow memory is address space, so under them their
// own RSS limit does the same (the options below).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SEEGRASP_CHECKER_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define SEEGRASP_CHECKER_SANITIZED 1
#endif
#endif

void cap_memory(std::uint64_t file_bytes) {
#if !defined(SEEGRASP_CHECKER_SANITIZED)
  const std::uint64_t cap = (std::uint64_t{1} << 30) + 2 * file_bytes;
  rlimit now{};
  if (getrlimit(RLIMIT_AS, &now) == 0 && now.rlim_cur != RLIM_INFINITY && now.rlim_cur <= cap) {
    return;
  }
  const rlimit limit{static_cast<rlim_t>(cap), static_cast<rlim_t>(cap)};
  setrlimit(RLIMIT_AS, &limit);
#else
  (void)file_bytes;
#endif
}

}  // namespace

extern "C" __attribute__((used)) const char* __asan_default_options() {
  return "hard_rss_limit_mb=2048";
}

// Under LeakSanitizer (the sanitizer builds): libhdf5 1.10.8 leaks some of its blocks while it
// refuses certain corrupt object headers, and refusing them is this program's job; it ends right
// after, so they cost the caller nothing. Allocations of our own stay checked.
extern "C" __attribute__((used)) const char* __lsan_default_suppressions() {
  return "leak:libhdf5_serial.so\n";
}

// Under ThreadSanitizer (the tsan build) a crash must end this program by its signal, as it does
// without the sanitizer, so that the caller can name it: TSan's own SEGV handler would exit 66.
extern "C" __attribute__((used)) const char* __tsan_default_options() {
  return "handle_segv=0 handle_sigbus=0 handle_sigfpe=0 hard_rss_limit_mb=2048";
}

int main(int argc, char** argv) {
  using namespace seegrasp::dataset;
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::cerr << "seegrasp-dataset-check: started by seegrasp's dataset reader to check a file in "
                 "a process of its own (docs/security.md); not meant to be run by hand\n";
    return 2;
  }
  return seegrasp::run_as_helper([&] {
    const detail::CheckRequest request = detail::parse_checker_arguments(args);
    if (request.path.empty()) {
      const std::string bytes = read_standard_input();
      cap_memory(bytes.size());
      detail::read_everything_libhdf5_reads(
          Reader::from_memory(bytes, request.name, request.options));
    } else {
      std::error_code ec;
      const std::uintmax_t size = std::filesystem::file_size(request.path, ec);
      cap_memory(ec ? 0 : static_cast<std::uint64_t>(size));
      detail::read_everything_libhdf5_reads(Reader(request.path, request.options));
    }
  });
}
