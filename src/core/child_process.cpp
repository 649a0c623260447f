#include "seegrasp/core/child_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <exception>
#include <sstream>

#include "discard_warnings.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp {
namespace {

// What the child reports: one kind byte, then the message.
constexpr char kOk = 'K';
constexpr char kFile = 'F';
constexpr char kFormat = 'M';
constexpr char kConfig = 'C';
constexpr char kError = 'E';
constexpr char kOther = 'S';

constexpr std::size_t kMaxMessage = 64 * 1024;  // bytes of an exception's message carried back

const char* signal_name(int signal) {
  switch (signal) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGILL: return "SIGILL";
    case SIGFPE: return "SIGFPE";
    case SIGABRT: return "SIGABRT";
    case SIGTRAP: return "SIGTRAP";
    case SIGSYS: return "SIGSYS";
    case SIGKILL: return "SIGKILL";
    case SIGTERM: return "SIGTERM";
    default: return "a signal";
  }
}

void write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the parent is gone: nothing to tell
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

void report(int fd, char kind, const char* message) {
  write_all(fd, &kind, 1);
  write_all(fd, message, std::min(std::strlen(message), kMaxMessage));
}

// The child's side: never returns.
[[noreturn]] void child(int fd, const std::function<void()>& work) {
  // A crash here must end the child with its signal, not in the caller's handler.
  for (const int s : {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, SIGTRAP, SIGSYS}) {
    std::signal(s, SIG_DFL);
  }
  sigset_t crashes;
  sigemptyset(&crashes);
  for (const int s : {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, SIGTRAP, SIGSYS}) {
    sigaddset(&crashes, s);
  }
  pthread_sigmask(SIG_UNBLOCK, &crashes, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  const rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
  detail::discard_warnings_in_this_process();
  try {
    work();
    report(fd, kOk, "");
  } catch (const FileError& e) {
    report(fd, kFile, e.what());
  } catch (const FormatError& e) {
    report(fd, kFormat, e.what());
  } catch (const ConfigError& e) {
    report(fd, kConfig, e.what());
  } catch (const Error& e) {
    report(fd, kError, e.what());
  } catch (const std::exception& e) {
    report(fd, kOther, e.what());
  } catch (...) {
    report(fd, kOther, "an exception that is not a std::exception");
  }
  ::_exit(0);
}

[[noreturn]] void rethrow(char kind, const std::string& message) {
  switch (kind) {
    case kFile: throw FileError(message);
    case kFormat: throw FormatError(message);
    case kConfig: throw ConfigError(message);
    case kError: throw Error(message);
    default: throw Error(message);
  }
}

}  // namespace

void run_in_child(const std::function<void()>& work, const std::string& what,
                  const ChildProcessOptions& options, std::unique_lock<std::mutex>* held) {
  if (!(std::isfinite(options.timeout_s) && options.timeout_s > 0)) {
    std::ostringstream out;
    out << "ChildProcessOptions.timeout_s = " << options.timeout_s << ": expected a number > 0";
    throw ConfigError(out.str());
  }
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw FileError(what + ": cannot start a process to check it: pipe: " + std::strerror(errno));
  }
  const pid_t pid = ::fork();
  if (held != nullptr && held->owns_lock()) held->unlock();  // in both processes
  if (pid == 0) {
    ::close(fds[0]);
    child(fds[1], work);
  }
  ::close(fds[1]);
  if (pid < 0) {
    const int e = errno;
    ::close(fds[0]);
    throw FileError(what + ": cannot start a process to check it: fork: " + std::strerror(e));
  }

  // Read the report until the child closes its end (it ends) or the time is up.
  std::string record;
  bool timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(options.timeout_s));
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;  // re-check the deadline
    char buffer[4096];
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // end of file: the child is done (or dead)
    if (record.size() < kMaxMessage + 1) record.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }

  if (timed_out) {
    std::ostringstream out;
    out << what << ": checking it in a child process took longer than " << options.timeout_s
        << " s (a library may loop forever on a corrupt input): refused";
    throw FormatError(out.str());
  }
  if (WIFSIGNALED(status)) {
    const int s = WTERMSIG(status);
    std::ostringstream out;
    out << what << ": the child process that checked it was killed by signal " << s << " ("
        << signal_name(s) << ")";
    if (s == SIGKILL) {
      out << ", perhaps for lack of memory";
    } else {
      out << ": the input is corrupt in a way that crashes the library reading it";
    }
    out << "; refused before this process read it";
    throw FormatError(out.str());
  }
  if (record.empty() || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ostringstream out;
    out << what << ": the child process that checked it ended without a result (exit status "
        << (WIFEXITED(status) ? WEXITSTATUS(status) : -1)
        << "): the input is corrupt in a way that breaks the library reading it; refused";
    throw FormatError(out.str());
  }
  if (record[0] == kOk) return;
  rethrow(record[0], record.substr(1));
}

}  // namespace seegrasp
