#include "seegrasp/eval/success_criteria.hpp"

#include <algorithm>
#include <limits>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::eval {

void SuccessCriteria::validate() const {
  constexpr const char* where = "SuccessCriteria";
  check::in_range(where, "position_tolerance_fraction", position_tolerance_fraction, 1e-6, 1.0);
  check::positive(where, "width_tolerance", width_tolerance);
  if (hold_ticks < 1) check::fail(where, "hold_ticks", hold_ticks, "an integer >= 1");
  check::non_negative(where, "finger_tip_depth", finger_tip_depth);
  check::positive(where, "finger_thickness", finger_thickness);
  check::positive(where, "finger_breadth", finger_breadth);
  check::non_negative(where, "table_clearance", table_clearance);
  check::positive(where, "lost_target_s", lost_target_s);
  check::positive(where, "standstill_speed", standstill_speed);
  if (standstill_ticks < 1) {
    check::fail(where, "standstill_ticks", standstill_ticks, "an integer >= 1");
  }
}

double fingertip_table_clearance(const SuccessCriteria& criteria,
                                 const Eigen::Isometry3d& base_T_camera,
                                 const Eigen::Vector3d& base_p_grasp, double width,
                                 const sim::TableConfig& table) {
  const Eigen::Vector3d x = base_T_camera.linear().col(0);  // across the closing direction
  const Eigen::Vector3d y = base_T_camera.linear().col(1);  // closing direction (hand y)
  const Eigen::Vector3d z = base_T_camera.linear().col(2);  // optical axis, toward the ball
  const Eigen::Vector3d tips = base_p_grasp + criteria.finger_tip_depth * z;
  const double inner = 0.5 * std::max(width, 0.0);
  const double outer = inner + criteria.finger_thickness;
  const double half_breadth = 0.5 * criteria.finger_breadth;
  double lowest = std::numeric_limits<double>::infinity();
  for (double side : {-1.0, 1.0}) {
    for (double across : {inner, outer}) {
      for (double b : {-half_breadth, half_breadth}) {
        const Eigen::Vector3d corner = tips + side * across * y + b * x;
        lowest = std::min(lowest, table.signed_distance(corner));
      }
    }
  }
  return lowest;
}

}  // namespace seegrasp::eval
