#pragma once
// The C1 ramp the experts' rules blend with, so that a label stays a continuous function of what
// the image shows (a network cannot learn a hard threshold on a pose it sees only roughly).
#include <algorithm>

namespace seegrasp {

// 0 at and below `lo`, 1 at and above `hi`, 3t^2 - 2t^3 in between (t the position from lo to
// hi); lo > hi gives the falling ramp (1 below hi, 0 above lo). lo != hi.
inline double smoothstep(double x, double lo, double hi) {
  const double t = std::clamp((x - lo) / (hi - lo), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace seegrasp
