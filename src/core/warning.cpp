#include "seegrasp/core/warning.hpp"

#include <atomic>
#include <cstdio>
#include <mutex>
#include <utility>

#include "discard_warnings.hpp"

namespace seegrasp {
namespace {

std::atomic<bool> discarding{false};

std::mutex& warning_mutex() {
  static std::mutex mutex;
  return mutex;
}

WarningHandler& installed() {
  static WarningHandler handler;  // empty: the default, stderr
  return handler;
}

}  // namespace

WarningHandler set_warning_handler(WarningHandler handler) {
  std::lock_guard<std::mutex> lock(warning_mutex());
  return std::exchange(installed(), std::move(handler));
}

void warn(const std::string& message) noexcept {
  if (discarding.load(std::memory_order_relaxed)) return;
  std::lock_guard<std::mutex> lock(warning_mutex());
  try {
    if (installed()) {
      installed()(message);
      return;
    }
  } catch (...) {
    return;
  }
  // One fputs, so that lines from several threads do not interleave.
  std::string line = "seegrasp: warning: ";
  try {
    line += message;
    line += '\n';
  } catch (...) {
    return;
  }
  std::fputs(line.c_str(), stderr);
}

namespace detail {
void discard_warnings_in_this_process() noexcept { discarding.store(true); }
}  // namespace detail

}  // namespace seegrasp
