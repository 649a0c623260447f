#pragma once
// Runs build/seegrasp as a user would, once as one process and once under mpirun, for the MPI
// tests. Each run gets its own process group, so a test can SIGKILL a whole job (mpirun
// and its ranks) the way a crashed node would end it.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace seegrasp::parallel::testing {

// mpirun's own options: any number of ranks on this machine (2 on a 1-core CI runner too), and
// as root (containers, CI) Open MPI wants to be told that it is meant.
inline std::vector<std::string> mpirun(int ranks) {
  std::vector<std::string> a = {SEEGRASP_MPIEXEC, "--oversubscribe", "-np", std::to_string(ranks)};
  if (::geteuid() == 0) a.push_back("--allow-run-as-root");
  return a;
}

inline std::vector<std::string> cli(std::vector<std::string> prefix,
                                    const std::vector<std::string>& args) {
  prefix.push_back(SEEGRASP_CLI);
  prefix.insert(prefix.end(), args.begin(), args.end());
  return prefix;
}

// Starts `args` in a new process group with stdout and stderr into `log`; returns the pid (= the
// group's id).
inline pid_t start(const std::vector<std::string>& args, const std::filesystem::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<std::string> copy = args;
    std::vector<char*> argv;
    for (auto& s : copy) argv.push_back(s.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here: no race with the kill below
  return pid;
}

inline int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Run {
  int status = 0;
  std::string output;
  bool ok() const { return WIFEXITED(status) && WEXITSTATUS(status) == 0; }
};

inline Run run(const std::vector<std::string>& args, const std::filesystem::path& log) {
  Run r;
  r.status = wait_for(start(args, log));
  r.output = read_text(log);
  return r;
}

}  // namespace seegrasp::parallel::testing
