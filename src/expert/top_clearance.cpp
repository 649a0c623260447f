#include "seegrasp/expert/top_clearance.hpp"

#include <algorithm>
#include <cmath>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/smoothstep.hpp"
#include "seegrasp/sim/grasp_axis.hpp"

namespace seegrasp::expert {

namespace {

constexpr double kRamp = 0.005;        // m either side of z_pass
constexpr double kHoverAbove = 0.005;  // m: the fingertips over the top while the hand centres

}  // namespace

TopClearance top_clearance(const sim::ObjectShape& object, double object_width,
                           double closed_width, double open_width, double margin) {
  if (!(margin >= 0.0) || !std::isfinite(open_width) || !std::isfinite(closed_width)) {
    throw ConfigError("top_clearance: expected finite widths and margin >= 0");
  }
  if (object.kind != sim::ObjectShape::Kind::Cylinder && object.kind != sim::ObjectShape::Kind::Box) {
    return {};
  }
  const double top_above_grasp = object.half_extents.z() - sim::grasp_point(object).z();
  const double needed = object_width + 2.0 * margin;
  const double pass_height = top_above_grasp + kFingertipPastTcp;
  return TopClearance{
      .pass_height = pass_height,
      // A scale with no room (w_s at the hand's full opening): fully open is all there is.
      .open_fraction = open_width > closed_width
                           ? std::clamp((needed - closed_width) / (open_width - closed_width), 0.0, 1.0)
                           : 1.0,
      .pass = TopPass{.height = pass_height + kHoverAbove, .slack = std::max(margin, 0.001)}};
}

void clear_top(ExpertCommand& command, const Eigen::Vector3d& camera_p_goal,
               const TopClearance& clearance) {
  if (clearance.open_fraction <= 0.0) return;
  const double z = camera_p_goal.z(), pass = clearance.pass_height;
  const double above = smoothstep(z, pass - kRamp, pass + kRamp);
  command.width_fraction =
      std::max(std::clamp(command.width_fraction, 0.0, 1.0), clearance.open_fraction * above);
}

}  // namespace seegrasp::expert
