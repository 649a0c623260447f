#include "seegrasp/dataset/layout.hpp"

#include <limits>

namespace seegrasp::dataset {

std::string demo_name(std::uint64_t index) { return "demo_" + std::to_string(index); }

std::optional<std::uint32_t> parse_demo_name(std::string_view name) {
  constexpr std::string_view kPrefix = "demo_";
  if (name.size() <= kPrefix.size() || name.substr(0, kPrefix.size()) != kPrefix) return {};
  const std::string_view digits = name.substr(kPrefix.size());
  // Canonical decimal only, so that each index has exactly one name.
  if (digits.size() > 10 || (digits.size() > 1 && digits[0] == '0')) return {};
  std::uint64_t value = 0;
  for (const char c : digits) {
    if (c < '0' || c > '9') return {};
    value = value * 10 + static_cast<std::uint64_t>(c - '0');
  }
  if (value > std::numeric_limits<std::uint32_t>::max()) return {};
  return static_cast<std::uint32_t>(value);
}

}  // namespace seegrasp::dataset
