#pragma once
// Internal to seegrasp::train: doubles written into metadata and logs so that they read back
// exactly.
#include <cstdio>
#include <string>

namespace seegrasp::train::detail {

// 17 significant digits read back exactly; "inf" and "nan" go through strtod as well.
inline std::string exact_number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

}  // namespace seegrasp::train::detail
