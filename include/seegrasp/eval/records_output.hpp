#pragma once
// The last raw output of a policy, for the end-of-episode metrics (gamma, e_w) that need the
// policy's own output rather than the limited command the Controller returns.
#include <array>

namespace seegrasp::eval {

class RecordsOutput {
 public:
  virtual ~RecordsOutput() = default;
  virtual const std::array<float, 4>& last_output() const = 0;
};

}  // namespace seegrasp::eval
