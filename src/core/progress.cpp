#include "seegrasp/core/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>

namespace seegrasp {

namespace {

struct Observer {
  ProgressObserver call;
  bool replace_output = false;
};

std::mutex g_observer_mutex;
std::shared_ptr<const Observer> g_observer;

// A copy, so the observer may be replaced while another thread calls this one.
std::shared_ptr<const Observer> current_observer() {
  std::lock_guard<std::mutex> lock(g_observer_mutex);
  return g_observer;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = std::lround(seconds);
  char buffer[32];
  if (s >= 3600) {
    std::snprintf(buffer, sizeof buffer, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  } else {
    std::snprintf(buffer, sizeof buffer, "%02ld:%02ld", s / 60, s % 60);
  }
  return buffer;
}
}  // namespace

void set_progress_observer(ProgressObserver observer, bool replace_output) {
  auto next = observer ? std::make_shared<const Observer>(Observer{std::move(observer),
                                                                   replace_output})
                       : nullptr;
  std::lock_guard<std::mutex> lock(g_observer_mutex);
  g_observer = std::move(next);
}

Progress::Progress(std::string label, std::uint64_t total, std::string unit, std::FILE* out,
                   double plain_interval_s)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      out_(out),
      terminal_(out != nullptr && ::isatty(::fileno(out)) != 0),
      plain_interval_s_(plain_interval_s),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() {
  if (!finished_ && terminal_ && printed_) std::fputc('\n', out_);
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double Progress::rate() const {
  const double t = elapsed_s();
  return t > 0 ? static_cast<double>(done_) / t : 0.0;
}

void Progress::notify(bool final_line) {
  const std::shared_ptr<const Observer> observer = current_observer();
  if (!observer) return;
  observer->call(ProgressEvent{.label = label_,
                               .unit = unit_,
                               .status = status_,
                               .done = done_,
                               .total = total_,
                               .elapsed_s = elapsed_s(),
                               .final = final_line});
}

void Progress::update(std::uint64_t done, const std::string& status) {
  done_ = done;
  if (!status.empty()) status_ = status;
  notify(false);
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (since >= (terminal_ ? 0.2 : plain_interval_s_)) {
    last_print_ = now;
    print(false);
  }
}

void Progress::finish(const std::string& status) {
  if (!status.empty()) status_ = status;
  finished_ = true;
  notify(true);
  print(true);
}

void Progress::print(bool final_line) {
  if (out_ == nullptr) return;
  if (const auto observer = current_observer(); observer && observer->replace_output) return;
  const double r = rate();
  const double eta = (total_ > 0 && r > 0) ? static_cast<double>(total_ - std::min(done_, total_)) / r
                                           : NAN;
  std::string line = label_;
  if (total_ > 0) {
    const double fraction = std::min(1.0, static_cast<double>(done_) / static_cast<double>(total_));
    if (terminal_) {
      const int width = 24;
      const int filled = static_cast<int>(fraction * width);
      line.append(" [").append(filled, '#').append(width - filled, '.').append("]");
    }
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, " %5.1f%% %llu/%llu %s", 100.0 * fraction,
                  static_cast<unsigned long long>(done_), static_cast<unsigned long long>(total_),
                  unit_.c_str());
    line += buffer;
  } else {
    // append() rather than a chain of operator+: GCC 12 flags the chain with a -Wrestrict false
    // positive at -O2.
    line.append(" ").append(std::to_string(done_)).append(" ").append(unit_);
  }
  char rate_text[96];
  std::snprintf(rate_text, sizeof rate_text, "  %.1f %s/s  %s %s", r, unit_.c_str(),
                final_line ? "took" : "eta", format_duration(final_line ? elapsed_s() : eta).c_str());
  line += rate_text;
  if (!status_.empty()) line.append("  ").append(status_);
  printed_ = true;
  if (terminal_) {
    std::fprintf(out_, "\r\033[K%s%s", line.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(out_, "%s\n", line.c_str());
  }
  std::fflush(out_);
}

}  // namespace seegrasp
