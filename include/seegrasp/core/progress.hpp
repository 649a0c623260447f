#pragma once
// Progress reporting for long CLI runs: a one-line bar with rate and ETA when stderr is a
// terminal, plain log lines (at most one every `plain_interval_s`) when it is not.
//
// A program that embeds the library (the Python package) can observe every Progress of the
// process with set_progress_observer(), e.g. to forward it to a callback of its own.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <string_view>

namespace seegrasp {

// One report of a Progress, as an observer sees it. The views are valid during the call only.
struct ProgressEvent {
  std::string_view label;   // "train", "generate", "eval policy/static"
  std::string_view unit;    // what is counted: "pairs", "episodes"
  std::string_view status;  // the latest status text ("loss 0.012"), or empty
  std::uint64_t done = 0;
  std::uint64_t total = 0;  // 0 = unknown
  double elapsed_s = 0.0;   // s since the Progress was made
  bool final = false;       // finish(): the last report of this Progress
};
using ProgressObserver = std::function<void(const ProgressEvent&)>;

// Installs the process-wide observer (an empty one removes it). Every Progress then calls it at
// each update() and finish(), from the thread that calls them, unthrottled; with
// `replace_output` the Progress objects print nothing themselves meanwhile. An exception from
// the observer propagates out of update()/finish(). Thread-safe.
void set_progress_observer(ProgressObserver observer, bool replace_output = true);

class Progress {
 public:
  // `total` may be 0 when unknown (no ETA then). `unit` names what is counted ("pairs").
  Progress(std::string label, std::uint64_t total, std::string unit, std::FILE* out = stderr,
           double plain_interval_s = 5.0);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Sets the absolute count and an optional status text ("loss 0.012"); cheap to call often.
  void update(std::uint64_t done, const std::string& status = {});
  // Prints the final line with the total time and mean rate.
  void finish(const std::string& status = {});

  double elapsed_s() const;
  double rate() const;  // units per second since start

 private:
  void print(bool final_line);
  void notify(bool final_line);

  std::string label_;
  std::string unit_;
  std::string status_;
  std::uint64_t total_;
  std::uint64_t done_ = 0;
  std::FILE* out_;
  bool terminal_;
  bool finished_ = false;
  bool printed_ = false;  // a line has been printed (the bar's line to end in the destructor)
  double plain_interval_s_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
};

}  // namespace seegrasp
