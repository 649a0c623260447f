#pragma once
// Stopping a running command cleanly. `seegrasp generate` turns SIGINT and SIGTERM into a stop
// request itself (StopSignals); a program that runs the commands in its own process (the Python
// package) sets the request from its own handler. The commands pass the request to the
// libraries' cancel hooks (generation, training, evaluation) and, once the library has stopped,
// throw Interrupted: main() then dies of the signal as the shell expects (exit status 128 +
// signal), an embedding program raises its own exception (KeyboardInterrupt).
#include <atomic>
#include <csignal>

#include "seegrasp/core/error.hpp"

namespace seegrasp::cli {

// The process-wide request, and the signal that made it (0: none or not a signal).
std::atomic<bool>& stop_requested();
std::atomic<int>& stop_signal();
// Clears both (before a command starts).
void clear_stop_request();

// A command stopped on request after leaving its files as documented (nothing half-written).
class Interrupted : public Error {
 public:
  explicit Interrupted(int signal, const std::string& what) : Error(what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

// Throws Interrupted for the current request (its signal, SIGINT when it was not a signal).
[[noreturn]] void throw_interrupted(const std::string& what);

// SIGINT and SIGTERM set the request while an object lives; the old handlers come back after.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ = {}, old_term_ = {};
};

}  // namespace seegrasp::cli
