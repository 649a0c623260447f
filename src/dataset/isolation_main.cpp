// seegrasp-dataset-check: the program dataset::Reader starts to open an untrusted dataset before
// the caller's process does (ReaderOptions::isolate, isolation.hpp). It reports through
// core/helper_process.hpp's record on its standard output; a crash or hang of libhdf5 ends it
// instead of the caller.
#include <unistd.h>

#include <cerrno>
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

}  // namespace

// Under LeakSanitizer (the sanitizer builds): libhdf5 1.10.8 leaks some of its blocks while it
// refuses certain corrupt object headers, and refusing them is this program's job; it ends right
// after, so they cost the caller nothing. Allocations of our own stay checked.
extern "C" __attribute__((used)) const char* __lsan_default_suppressions() {
  return "leak:libhdf5_serial.so\n";
}

// Under ThreadSanitizer (the tsan build) a crash must end this program by its signal, as it does
// without the sanitizer, so that the caller can name it: TSan's own SEGV handler would exit 66.
extern "C" __attribute__((used)) const char* __tsan_default_options() {
  return "handle_segv=0 handle_sigbus=0 handle_sigfpe=0";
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
      detail::read_everything_libhdf5_reads(
          Reader::from_memory(bytes, request.name, request.options));
    } else {
      detail::read_everything_libhdf5_reads(Reader(request.path, request.options));
    }
  });
}
