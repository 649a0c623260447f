#include "seegrasp/core/resource_usage.hpp"

#include <sys/resource.h>

namespace seegrasp {

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

}  // namespace seegrasp
