#pragma once
// Whole-number options (--pairs, --seed, --episodes, ...): digits only, in a range. CLI11 reads
// "-1" into an unsigned option as 2^64 - 1 (generate --pairs -1 then ran until killed), so every
// count and seed goes through this check before it is converted.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>

namespace seegrasp::cli {

inline CLI::Validator whole_number(std::uint64_t lo, std::uint64_t hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        const bool digits =
            !text.empty() && text.size() <= 20 &&
            text.find_first_not_of("0123456789") == std::string::npos;
        std::uint64_t value = 0;
        bool fits = digits;
        for (std::size_t i = 0; fits && i < text.size(); ++i) {
          const auto d = static_cast<std::uint64_t>(text[i] - '0');
          fits = value <= (UINT64_MAX - d) / 10;
          value = value * 10 + d;
        }
        if (!fits || value < lo || value > hi) {
          return "\"" + text + "\": expected a whole number in " + range;
        }
        return {};
      },
      "INT in " + range);
}

// A seed: any whole number that fits 64 bits, written without a sign.
inline CLI::Validator seed_number() { return whole_number(0, UINT64_MAX); }

}  // namespace seegrasp::cli
