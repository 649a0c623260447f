#include "run_files.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/core/untrusted_text.hpp"

namespace seegrasp::dagger::detail {

namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

double number_of(const Json& j) {
  return j.is_number() ? j.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

Json read_json(const fs::path& path) {
  const std::string text = read_file(path, kMaxJsonBytes);
  check_json_nesting(text, path.string());
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    throw FormatError(path.string() + ": not JSON (" + e.what() + ")");
  }
}

void write_json(const fs::path& path, const Json& j) {
  write_file_atomically(path, j.dump(2) + "\n");
}

std::uint64_t mix(std::uint64_t seed, std::uint64_t salt, int round) {
  std::uint64_t state = seed ^ salt;
  state = splitmix64(state) + static_cast<std::uint64_t>(round);
  return splitmix64(state);
}

}  // namespace seegrasp::dagger::detail
