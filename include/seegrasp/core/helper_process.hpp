#pragma once
// Runs a risky piece of work in a separate helper program, so that a library that crashes or
// hangs on a hostile input takes the helper down, not the caller.
//
// The dataset reader uses it before libhdf5 opens an untrusted file in this process: libhdf5
// 1.10 dereferences NULL on a corrupt local heap and loops forever on a corrupt global heap,
// faults that no check of ours can rule out in general (docs/security.md).
//
// The helper is a program of its own, started with posix_spawn() (a fresh exec: nothing of the
// caller's state, locks or threads is copied into it). An earlier version forked the caller
// without exec, and a fork of a threaded process may deadlock in the child on any lock another
// thread held at that moment (the allocator's, libhdf5's, OpenMP's): robot programs, MPI ranks
// and Python callers are all threaded. The helper's main() calls run_as_helper(), which runs the
// work and writes a one-record report to its standard output; the caller reads it and turns
// what happened into an exception of the same kind:
//   work returned                        -> run_helper returns
//   work threw FileError, FormatError, ConfigError or another Error -> the same type, message
//   the helper died of a signal (a crash) -> FormatError "<what>: ... signal 11 (SIGSEGV) ..."
//   the helper ended without a report    -> FormatError "<what>: ... ended without a result ..."
//                                           (a sanitizer's report ends it that way)
//   the helper ran past timeout_s        -> the helper is killed, FormatError "<what>: ... took
//                                           longer than ..."
//   the program cannot be started        -> FileError "<what>: cannot start the checker ..."
//
// The helper starts with every signal at its default action and none blocked, no core dumps
// (run_as_helper sets that), the caller's environment, standard error shared with the caller
// and every other descriptor closed. Warnings (core/warning.hpp) raised in it are dropped.
//
// Threading: run_helper may be called from any thread, several at once.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace seegrasp {

struct HelperProcessOptions {
  double timeout_s = 600.0;  // s, > 0: the helper is killed after this long
  // A descriptor the helper gets as its standard input (e.g. a memfd holding bytes to check);
  // -1: /dev/null. The caller keeps it open (and closes it) itself.
  int stdin_fd = -1;
};

// Starts `program` with `args` (argv[1...]) and waits for its report. Throws as described above;
// ConfigError for a timeout_s that is not > 0.
void run_helper(const std::filesystem::path& program, const std::vector<std::string>& args,
                const std::string& what, const HelperProcessOptions& options = {});

// The helper's side: runs `work`, writes the report to standard output and returns the exit
// status for main() (0 once the report is written). Never throws.
int run_as_helper(const std::function<void()>& work) noexcept;

}  // namespace seegrasp
