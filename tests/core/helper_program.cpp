// The helper program that tests/core/helper_process_test.cpp starts: argv[1] says what to do.
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <thread>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/helper_process.hpp"
#include "seegrasp/core/warning.hpp"

// Under ThreadSanitizer (the tsan build) a crash must end this program by its signal, as it does
// without the sanitizer, so that the caller can name it: TSan's own SEGV handler would exit 66.
extern "C" __attribute__((used)) const char* __tsan_default_options() {
  return "handle_segv=0 handle_sigbus=0 handle_sigfpe=0";
}

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "exit3") ::_exit(3);  // ends without a report, as a library calling exit() would
  return seegrasp::run_as_helper([&] {
    using namespace seegrasp;
    if (mode == "ok") return;
    if (mode == "file") throw FileError("a: gone");
    if (mode == "format") throw FormatError("b: bad byte 7");
    if (mode == "config") throw ConfigError("c.field = 1: expected 2");
    if (mode == "runtime") throw std::runtime_error("d");
    if (mode == "segv") std::raise(SIGSEGV);
    if (mode == "abort") std::abort();
    if (mode == "warn") warn("from the helper");
    if (mode == "loop") {
      for (;;) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (mode == "stdin") {
      // Echoes its standard input back in the message, so the test sees what arrived.
      const std::string in((std::istreambuf_iterator<char>(std::cin)),
                           std::istreambuf_iterator<char>());
      throw FormatError("stdin: " + in);
    }
    if (mode == "args") {
      std::string all;
      for (int i = 2; i < argc; ++i) all += std::string("[") + argv[i] + "]";
      throw FormatError(all);
    }
    if (mode == "fds") {
      // Only the three standard streams may arrive.
      for (int fd = 3; fd < 64; ++fd) {
        if (::fcntl(fd, F_GETFD) != -1) throw Error("descriptor " + std::to_string(fd) + " open");
      }
    }
  });
}
