#pragma once
// The expert's label for any state a controller reaches, not only the states of the expert's own
// demonstrations: far, near, past the goal, beside the object, with the object moving. It is what
// the generator records (the field of expert_field.hpp at the true relative pose, components
// clipped to the label range, the width fraction clamped to [0, 1]) plus, optionally, the
// object's own velocity as a feed-forward term: an expert that follows a moving object moves with
// it and closes the remaining displacement on top. For a resting object the two agree exactly.
//
// What the label cannot know: the network sees one image, so two states with the same image but
// different object velocities get different feed-forward labels; the network learns their mean.
// With symmetric motions (lines in random directions, circles both ways) that mean is the field
// where the images carry no hint of motion, and leans with the motion where they do (a policy that
// lags a moving object sees it off-centre in the direction of motion).
//
// Frames and units: camera (tool) frame, m, m/s. Pure and deterministic.
#include <Eigen/Core>
#include <array>

#include "seegrasp/expert/expert_field.hpp"

namespace seegrasp::expert {

// The ground truth of one camera frame.
struct LabelState {
  // m: where the camera sits at its grasp pose ("goal"), in the current camera frame
  Eigen::Vector3d camera_p_goal = Eigen::Vector3d::Zero();
  double object_radius = 0.0;  // m, > 0
  // m/s: the object's velocity (base frame motion) expressed in the current camera axes
  Eigen::Vector3d camera_v_object = Eigen::Vector3d::Zero();
  TopPass top{};  // a full-width top to come down past centred (expert_field.hpp)
};

struct ExpertLabel {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s, camera frame, after clipping
  double width_fraction = 1.0;                         // in [0, 1]; 1 = open, 0 = closed to w_s
  // [vx, vy, vz, width] normalised to [0, 1] with the dataset's convention (velocities over
  // [-velocity_limit, +velocity_limit], the width fraction as it is).
  std::array<float, 4> normalized{};
  int clipped = 0;  // velocity components cut to +-velocity_limit
};

// Replaces the label's command by `command` (physical units, e.g. the field's after the turning
// or top-clearance rules; velocities within +-velocity_limit), normalised as expert_label()
// normalises. `clipped` is kept.
void set_command(ExpertLabel& label, const ExpertCommand& command, double velocity_limit);

// The label of `state`. `feed_forward`: add the object's velocity to the field's (see above).
// `velocity_limit` (m/s, > 0): the label range per component. Throws ConfigError for a
// non-finite state, a radius <= 0 or a bad limit.
ExpertLabel expert_label(const ExpertFieldConfig& field, double velocity_limit,
                         const LabelState& state, bool feed_forward);

}  // namespace seegrasp::expert
