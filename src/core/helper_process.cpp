#include "seegrasp/core/helper_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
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

extern char** environ;

namespace seegrasp {
namespace {

// What the helper reports: one kind byte, then the message.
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
    if (n <= 0) return;  // the caller is gone: nothing to tell
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

void report(char kind, const char* message) {
  write_all(STDOUT_FILENO, &kind, 1);
  write_all(STDOUT_FILENO, message, std::min(std::strlen(message), kMaxMessage));
}

[[noreturn]] void rethrow(char kind, const std::string& message) {
  switch (kind) {
    case kFile: throw FileError(message);
    case kFormat: throw FormatError(message);
    case kConfig: throw ConfigError(message);
    default: throw Error(message);
  }
}

// posix_spawn's attribute and file-action objects, released on every path out.
struct SpawnSetup {
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attributes;
  int failed = 0;  // the first error code of setting them up

  SpawnSetup(int stdin_fd, int stdout_fd) {
    posix_spawn_file_actions_init(&actions);
    posix_spawnattr_init(&attributes);
    const auto keep = [&](int rc) {
      if (failed == 0) failed = rc;
    };
    if (stdin_fd < 0) {
      keep(posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0));
    } else {
      keep(posix_spawn_file_actions_adddup2(&actions, stdin_fd, STDIN_FILENO));
    }
    keep(posix_spawn_file_actions_adddup2(&actions, stdout_fd, STDOUT_FILENO));
    // Nothing of the caller's but the three standard streams: not its files, sockets or pipes.
    keep(posix_spawn_file_actions_addclosefrom_np(&actions, STDERR_FILENO + 1));
    sigset_t none;
    sigemptyset(&none);
    sigset_t all;
    sigfillset(&all);
    keep(posix_spawnattr_setsigmask(&attributes, &none));
    keep(posix_spawnattr_setsigdefault(&attributes, &all));
    keep(posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF));
  }
  ~SpawnSetup() {
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
  }
  SpawnSetup(const SpawnSetup&) = delete;
  SpawnSetup& operator=(const SpawnSetup&) = delete;
};

pid_t spawn(const std::filesystem::path& program, const std::vector<std::string>& args,
            int stdin_fd, int stdout_fd, const std::string& what) {
  std::vector<std::string> words{program.string()};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  SpawnSetup setup(stdin_fd, stdout_fd);
  pid_t pid = -1;
  int rc = setup.failed;
  if (rc == 0) {
    rc = ::posix_spawn(&pid, words[0].c_str(), &setup.actions, &setup.attributes, argv.data(),
                       environ);
  }
  if (rc != 0) {
    throw FileError(what + ": cannot start the checker \"" + program.string() +
                    "\": " + std::strerror(rc));
  }
  return pid;
}

// Reads the helper's report until it closes its end (it ended) or the time is up.
std::string read_report(int fd, double timeout_s, bool& timed_out) {
  std::string record;
  timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout_s));
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      timed_out = true;
      return record;
    }
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (ready <= 0) continue;  // interrupted or nothing yet: re-check the deadline
    char buffer[4096];
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return record;  // end of file: the helper is done (or dead)
    if (record.size() < kMaxMessage + 1) record.append(buffer, static_cast<std::size_t>(n));
  }
}

[[noreturn]] void throw_signal(const std::string& what, int s) {
  std::ostringstream out;
  out << what << ": the process that checked it was killed by signal " << s << " ("
      << signal_name(s) << ")";
  if (s == SIGKILL) {
    out << ", perhaps for lack of memory";
  } else {
    out << ": the input is corrupt in a way that crashes the library reading it";
  }
  out << "; refused before this process read it";
  throw FormatError(out.str());
}

}  // namespace

void run_helper(const std::filesystem::path& program, const std::vector<std::string>& args,
                const std::string& what, const HelperProcessOptions& options) {
  if (!(std::isfinite(options.timeout_s) && options.timeout_s > 0)) {
    std::ostringstream out;
    out << "HelperProcessOptions.timeout_s = " << options.timeout_s << ": expected a number > 0";
    throw ConfigError(out.str());
  }
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw FileError(what + ": cannot start a process to check it: pipe: " + std::strerror(errno));
  }
  pid_t pid = -1;
  try {
    pid = spawn(program, args, options.stdin_fd, fds[1], what);
  } catch (...) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw;
  }
  ::close(fds[1]);
  bool timed_out = false;
  const std::string record = read_report(fds[0], options.timeout_s, timed_out);
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  pid_t waited = -1;
  while ((waited = ::waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
  }
  // A caller that ignores SIGCHLD has its children reaped for it (ECHILD): the report decides.
  const bool reaped_elsewhere = waited < 0;

  if (timed_out) {
    std::ostringstream out;
    out << what << ": checking it in a separate process took longer than " << options.timeout_s
        << " s (a library may loop forever on a corrupt input): refused";
    throw FormatError(out.str());
  }
  if (!reaped_elsewhere && WIFSIGNALED(status)) throw_signal(what, WTERMSIG(status));
  const bool exited_cleanly = reaped_elsewhere || (WIFEXITED(status) && WEXITSTATUS(status) == 0);
  if (record.empty() || !exited_cleanly) {
    std::ostringstream out;
    out << what << ": the process that checked it ended without a result (exit status "
        << (!reaped_elsewhere && WIFEXITED(status) ? WEXITSTATUS(status) : -1)
        << "): the input is corrupt in a way that breaks the library reading it; refused";
    throw FormatError(out.str());
  }
  if (record[0] == kOk) return;
  rethrow(record[0], record.substr(1));
}

int run_as_helper(const std::function<void()>& work) noexcept {
  const rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
  std::signal(SIGPIPE, SIG_IGN);
  detail::discard_warnings_in_this_process();
  try {
    work();
    report(kOk, "");
  } catch (const FileError& e) {
    report(kFile, e.what());
  } catch (const FormatError& e) {
    report(kFormat, e.what());
  } catch (const ConfigError& e) {
    report(kConfig, e.what());
  } catch (const Error& e) {
    report(kError, e.what());
  } catch (const std::exception& e) {
    report(kOther, e.what());
  } catch (...) {
    report(kOther, "an exception that is not a std::exception");
  }
  return 0;
}

}  // namespace seegrasp
