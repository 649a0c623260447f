#pragma once
// "a,b,c" options (--tilt 0,15,30, --q q1,...,q7, --ball x,y,z): parsed into finite numbers, or a
// ConfigError that names the option, the text and the item that is not a number.
#include <cmath>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include "seegrasp/core/error.hpp"

namespace seegrasp::cli {

inline std::vector<double> parse_number_list(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v)) {
      throw ConfigError(option + " = \"" + text + "\": '" + item +
                        "' is not a finite number (expected a number or a comma-separated list)");
    }
    values.push_back(v);
  }
  if (values.empty()) throw ConfigError(option + " = \"\": expected a number");
  return values;
}

}  // namespace seegrasp::cli
