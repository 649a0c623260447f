#pragma once
// Progress reporting for long CLI runs: a one-line bar with rate and ETA when stderr is a
// terminal, plain log lines (at most one every `plain_interval_s`) when it is not.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace seegrasp {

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

  std::string label_;
  std::string unit_;
  std::string status_;
  std::uint64_t total_;
  std::uint64_t done_ = 0;
  std::FILE* out_;
  bool terminal_;
  bool finished_ = false;
  double plain_interval_s_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
};

}  // namespace seegrasp
