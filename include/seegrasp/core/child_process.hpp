#pragma once
// Runs a piece of work in a child process first, so that a library that crashes or hangs on a
// hostile input takes the child down, not the caller.
//
// The dataset reader uses it before libhdf5 opens an untrusted file in this process: libhdf5
// 1.10 dereferences NULL on a corrupt local heap and loops forever on a corrupt global heap,
// faults that no check of ours can rule out in general (docs/security.md). The child is made
// with fork(), runs `work` on its copy of the process, reports success or the exception it threw
// through a pipe, and ends with _exit() (no atexit handlers, no flushing of the parent's files).
// The parent turns what happened into an exception of the same kind:
//   work returned          -> returns
//   work threw FileError, FormatError, ConfigError or another Error -> the same type, message
//   the child died of a signal (a crash) -> FormatError "<what>: ... signal 11 (SIGSEGV) ..."
//   the child ran past timeout_s        -> the child is killed, FormatError "<what>: ... took
//                                          longer than ..."
//   fork() or the pipe failed           -> FileError "<what>: cannot start ..."
//
// Cost: one fork() (copying the page tables: ~0.1 ms per 100 MB the caller has mapped) plus the
// work done twice, once in the child and once for real. docs/dataset.md has the measurement.
//
// In the child: the default action for SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, SIGTRAP and
// SIGSYS (so that a handler the caller installed, a crash reporter or a sanitizer's, does not run
// on the child's crash), no core dumps, SIGPIPE ignored, warnings (core/warning.hpp) dropped.
// Only the calling thread exists in the child: `work` must not need another thread of the
// caller, nor a lock another thread might hold at the moment of the fork (the caller passes
// such a lock as `held_across_fork`: held while forking, released in both processes after).
//
// Threading: may be called from any thread, several at once.
#include <functional>
#include <mutex>
#include <string>

namespace seegrasp {

struct ChildProcessOptions {
  double timeout_s = 600.0;  // s, > 0: the child is killed after this long
};

// Throws as described above; ConfigError for a timeout_s that is not > 0.
void run_in_child(const std::function<void()>& work, const std::string& what,
                  const ChildProcessOptions& options = {},
                  std::unique_lock<std::mutex>* held_across_fork = nullptr);

}  // namespace seegrasp
