#pragma once
// How the network's 4 outputs map to a command. Training labels are normalised per component to
// [0, 1] (paper §3: "all data are normalized to 0-1"):
//   normalised = (physical - action_min) / (action_max - action_min)
// so a raw output maps back with physical = action_min + raw * (action_max - action_min).
// Component order is the network's: [vx, vy, vz, width]. vx, vy, vz are the camera frame
// linear velocity in m/s; width is the gripper command in the dataset's unit (metres, or the
// normalised opening 1 = open, 0 = at the object's setting, see paper NOTES).
// The trainer fills it from the dataset; it is stored in the model file (metadata "action_min",
// "action_max") so that the controller needs nothing else.
//
// C++17 (reachable from the controller's headers).
#include <array>

namespace seegrasp::nn {

struct LabelNormalization {
  // What a bound can mean: a velocity within +-10 m/s (the Panda's Cartesian limit is 1.7 m/s),
  // a width within +-1 (metres, or the opening fraction 0..1).
  static constexpr double kMaxSpeed = 10.0;
  static constexpr double kMaxWidth = 1.0;

  std::array<double, 4> action_min = {0.0, 0.0, 0.0, 0.0};
  std::array<double, 4> action_max = {1.0, 1.0, 1.0, 1.0};
  // rad/s: the yaw output's range, normalised = (yaw_rate + limit) / (2 limit); 0 = the model has
  // no yaw output (metadata "yaw_rate_limit", absent then). At most kMaxYawRate.
  double yaw_rate_limit = 0.0;
  static constexpr double kMaxYawRate = 10.0;
  bool has_yaw() const { return yaw_rate_limit > 0.0; }
  // Raw yaw output -> rad/s, and back (the label).
  double yaw_to_physical(float raw) const { return (2.0 * raw - 1.0) * yaw_rate_limit; }
  float yaw_to_normalized(double yaw_rate) const {
    return static_cast<float>((yaw_rate + yaw_rate_limit) / (2.0 * yaw_rate_limit));
  }

  // Throws ConfigError: every bound finite, within kMaxSpeed (velocities) or kMaxWidth (the
  // width), and action_max[i] > action_min[i]; yaw_rate_limit 0 or in (0, kMaxYawRate].
  void validate() const;

  // Raw network output (normalised) -> physical command [vx, vy, vz (m/s), width].
  std::array<double, 4> to_physical(const std::array<float, 4>& raw) const;
  // Physical command -> normalised label (what the network is trained to output).
  std::array<float, 4> to_normalized(const std::array<double, 4>& physical) const;

  bool operator==(const LabelNormalization& other) const {
    return action_min == other.action_min && action_max == other.action_max &&
           yaw_rate_limit == other.yaw_rate_limit;
  }
  bool operator!=(const LabelNormalization& other) const { return !(*this == other); }
};

}  // namespace seegrasp::nn
