#pragma once
// RUN/log.csv: one row every log_every_steps steps and one per validation.
//
//   step,epoch,lr,train_loss,valid_loss,valid_loss_final,valid_mse_vx,valid_mse_vy,valid_mse_vz,
//   valid_mse_width,pairs_per_s,elapsed_s
//
// step: optimiser steps completed; epoch: step / steps_per_epoch (fractional); lr: the rate of
// the steps just taken; train_loss: mean training MSE of the steps since the previous row;
// valid_*: MSE on mask/valid (empty cells when the row has no validation; _final is over the
// last quarter of each demonstration, the approach to the goal); pairs_per_s: training pairs per
// second of step time since the previous row; elapsed_s: wall time of the run so far, s.
// Losses are in normalised label units (labels in [0, 1]).
//
// Rows are appended and flushed one by one. A resumed run first drops the rows after its
// checkpoint's step (and a torn last line), so the file reads as one uninterrupted run.
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

namespace seegrasp::train {

struct LogRow {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  std::int64_t step = 0;
  double epoch = 0.0;
  double learning_rate = 0.0;
  double train_loss = kNone;
  double valid_loss = kNone;
  double valid_loss_final = kNone;
  std::array<double, 4> valid_mse = {kNone, kNone, kNone, kNone};
  double pairs_per_s = 0.0;
  double elapsed_s = 0.0;
};

// The header line (without the newline).
const char* log_header();

class TrainingLog {
 public:
  // Opens `path` for appending. keep_up_to_step = 0 starts a new file (just the header);
  // otherwise the rows with step <= keep_up_to_step are kept and the rest dropped (rewritten
  // atomically). Throws FileError naming the path.
  TrainingLog(const std::filesystem::path& path, std::int64_t keep_up_to_step);
  ~TrainingLog();
  TrainingLog(const TrainingLog&) = delete;
  TrainingLog& operator=(const TrainingLog&) = delete;

  // Appends and flushes one row. Throws FileError.
  void append(const LogRow& row);

  // One row as text (no newline): NaN cells are empty.
  static std::string format(const LogRow& row);

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
};

}  // namespace seegrasp::train
