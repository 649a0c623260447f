#pragma once
// The fingertips pass a full-width top open: an upright can or box is as wide at its top edge as
// anywhere, so a hand that closes on Eq. 3's schedule (keyed to the distance to the grasp point)
// reaches the top edge already narrower than the object and lands a finger on it. While the
// fingertips are above the top the expert keeps the hand at least `margin` wider than the object
// on each side; once they are past it the schedule closes on the rest of the approach.
//
// With z the approach still to go along the optical axis (camera_p_goal.z) and z_pass the value
// at which the fingertips reach the top's height (the top's height above the grasp point plus
// the 9 mm the fingertips reach past the TCP), the width fraction becomes
//   max(n, n_open * smoothstep(z; z_pass - 5 mm, z_pass + 5 mm)),
// n_open the fraction that leaves the margin: smooth in z, so the label stays a continuous
// function of what the image shows (the top's size in the image gives the distance to it).
// The fingertips must also come down past the top centred on it: with the funnel (slope 0.5) an
// approach from the outer rings is still about twice its height off the axis there, and the
// open hand, 5 mm wider than a 70 mm can on each side, sweeps into it sideways. So the field
// aims above the top while the hand is off its axis (expert_field.hpp's TopPass: the fingertips
// 5 mm over the top, the slack the margin) and comes down once it is centred.
// A sphere, an apple and a lying can narrow towards their top: no constraint (n_open = 0).
//
// Units: m. Pure functions.
#include <Eigen/Core>

#include "seegrasp/expert/expert_field.hpp"
#include "seegrasp/sim/object_shape.hpp"

namespace seegrasp::expert {

// m: how far the Franka Hand's fingertips reach past the TCP (the pads' centre; docs/simulation.md).
inline constexpr double kFingertipPastTcp = 0.009;

struct TopClearance {
  double pass_height = 0.0;    // m, z_pass
  double open_fraction = 0.0;  // n_open in [0, 1]; 0: no full-width top, nothing changes
  TopPass pass{};              // the field's centring above the top (height 0: none)
};

// For `object` (w its width across the fingers), on a label scale whose n = 0 is `closed_width`
// and n = 1 `open_width` (m), with `margin` (m, >= 0) each side; a scale without room
// (closed_width >= open_width) keeps the hand fully open. Throws ConfigError for a negative
// margin or a non-finite width.
TopClearance top_clearance(const sim::ObjectShape& object, double object_width,
                           double closed_width, double open_width, double margin = 0.005);

// `command` (the expert's, physical units, at `camera_p_goal`) under the clearance: the width
// fraction max(n, n_open * ramp(z)).
void clear_top(ExpertCommand& command, const Eigen::Vector3d& camera_p_goal,
               const TopClearance& clearance);

}  // namespace seegrasp::expert
