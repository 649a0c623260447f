#include "seegrasp/train/training_log.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::train {

namespace {
std::string cell(double v, const char* format) {
  if (!std::isfinite(v)) return {};
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}
}  // namespace

const char* log_header() {
  return "step,epoch,lr,train_loss,valid_loss,valid_loss_final,valid_mse_vx,valid_mse_vy,"
         "valid_mse_vz,valid_mse_width,pairs_per_s,elapsed_s";
}

std::string TrainingLog::format(const LogRow& r) {
  std::string line = std::to_string(r.step);
  line += "," + cell(r.epoch, "%.4f");
  line += "," + cell(r.learning_rate, "%.6g");
  line += "," + cell(r.train_loss, "%.8g");
  line += "," + cell(r.valid_loss, "%.8g");
  line += "," + cell(r.valid_loss_final, "%.8g");
  for (const double m : r.valid_mse) line += "," + cell(m, "%.8g");
  line += "," + cell(r.pairs_per_s, "%.1f");
  line += "," + cell(r.elapsed_s, "%.2f");
  return line;
}

TrainingLog::TrainingLog(const std::filesystem::path& path, std::int64_t keep_up_to_step)
    : path_(path) {
  std::string kept = std::string(log_header()) + "\n";
  if (keep_up_to_step > 0 && std::filesystem::exists(path)) {
    const std::string old = read_file(path, std::uintmax_t{1} << 30);
    std::istringstream in(old);
    std::string line;
    bool first = true;
    std::size_t consumed = 0;
    while (std::getline(in, line)) {
      consumed += line.size() + 1;
      // A line without its newline is the torn end of a killed run.
      if (consumed > old.size()) break;
      if (first) {
        first = false;
        continue;  // the header: written anew
      }
      char* end = nullptr;
      const long long step = std::strtoll(line.c_str(), &end, 10);
      if (end == line.c_str() || *end != ',') continue;
      if (step <= keep_up_to_step) kept += line + "\n";
    }
  }
  write_file_atomically(path, kept);
  file_ = std::fopen(path.c_str(), "a");
  if (file_ == nullptr) {
    throw FileError(path.string() + ": cannot open for appending: " + std::strerror(errno));
  }
}

TrainingLog::~TrainingLog() {
  if (file_ != nullptr) std::fclose(file_);
}

void TrainingLog::append(const LogRow& row) {
  const std::string line = format(row) + "\n";
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0) {
    throw FileError(path_.string() + ": cannot append a row: " + std::strerror(errno));
  }
}

}  // namespace seegrasp::train
