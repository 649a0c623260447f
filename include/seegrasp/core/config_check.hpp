#pragma once
// Requirements on configuration fields, for config structs' validate(): each helper throws
// ConfigError with a message "<where>.<field> = <value>: expected <rule>".
#include <cmath>
#include <sstream>
#include <string_view>

#include "seegrasp/core/error.hpp"

namespace seegrasp::check {

template <typename T>
[[noreturn]] void fail(std::string_view where, std::string_view field, const T& value,
                       std::string_view expected) {
  std::ostringstream out;
  out << where << "." << field << " = " << value << ": expected " << expected;
  throw ConfigError(out.str());
}

inline void finite(std::string_view where, std::string_view field, double value) {
  if (!std::isfinite(value)) fail(where, field, value, "a finite number");
}

inline void positive(std::string_view where, std::string_view field, double value) {
  if (!(std::isfinite(value) && value > 0)) fail(where, field, value, "a finite number > 0");
}

inline void non_negative(std::string_view where, std::string_view field, double value) {
  if (!(std::isfinite(value) && value >= 0)) fail(where, field, value, "a finite number >= 0");
}

inline void in_range(std::string_view where, std::string_view field, double value, double lo,
                     double hi) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    std::ostringstream rule;
    rule << "a number in [" << lo << ", " << hi << "]";
    fail(where, field, value, rule.str());
  }
}

}  // namespace seegrasp::check
