#include "stop_request.hpp"

namespace seegrasp::cli {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
// Lock-free atomics are what a signal handler may touch.
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

extern "C" void on_stop_signal(int signal) {
  g_signal.store(signal);
  g_stop.store(true);
}

}  // namespace

std::atomic<bool>& stop_requested() { return g_stop; }
std::atomic<int>& stop_signal() { return g_signal; }

void clear_stop_request() {
  g_signal.store(0);
  g_stop.store(false);
}

void throw_interrupted(const std::string& what) {
  const int signal = g_signal.load();
  throw Interrupted(signal != 0 ? signal : SIGINT, what);
}

StopSignals::StopSignals() {
  struct sigaction action = {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, &old_int_);
  sigaction(SIGTERM, &action, &old_term_);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

}  // namespace seegrasp::cli
