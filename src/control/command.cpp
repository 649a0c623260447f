#include "seegrasp/control/command.hpp"

namespace seegrasp::control {

const char* to_string(Status status) {
  switch (status) {
    case Status::Approaching:
      return "approaching";
    case Status::Converged:
      return "converged";
    case Status::NoTarget:
      return "no target";
    case Status::Fault:
      return "fault";
  }
  return "unknown";
}

}  // namespace seegrasp::control
