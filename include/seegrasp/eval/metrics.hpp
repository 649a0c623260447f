#pragma once
// The paper's metrics (§4.4) and the motion statistics of an episode, as pure functions on
// sampled signals, so that each can be tested on synthetic input (tests/eval/metrics_test.cpp).
//
//   gamma  = |v|                                  Eq. 5, m/s: the policy's speed at the target
//   e_w    = (w_t - w_s) / (w_max - w_s)          Eq. 6, normalised and signed as the paper's
//                                                 Table 1 (negative: narrower than the object's
//                                                 setting); |.| of it is Eq. 6 as printed
//   s      = v_g / v_a                            Eq. 7, synergy, both normalised:
//            v_g = -(dw/dt) / max_width_speed     closing speed of the gripper (> 0 closing)
//            v_a = |v| / max_speed                speed of the arm
//            defined only where v_a >= min_arm_speed (the ratio has no meaning at rest)
//
// Units: m, m/s, s. Threading: pure functions.
#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace seegrasp::eval {

// Eq. 5: the Euclidean norm of a velocity (m/s).
double gamma_metric(const Eigen::Vector3d& velocity);

// Eq. 6, normalised and signed: (width - object_width) / (max_width - object_width). Throws
// ConfigError unless max_width > object_width >= 0 and width is finite.
double normalized_width_error(double width, double object_width, double max_width);

struct SynergyNormalization {
  double max_speed = 0.25;        // m/s: v_a = |v| / max_speed, > 0
  double max_width_speed = 0.1;   // m/s: v_g = -dw/dt / max_width_speed, > 0
  double min_arm_speed = 0.02;    // normalised v_a below which s is undefined, > 0
  // Throws ConfigError naming the field.
  void validate() const;
};

struct SynergySample {
  double time = 0.0;      // s
  double distance = 0.0;  // m, to the grasp pose at that tick
  double arm = 0.0;       // v_a, normalised
  double gripper = 0.0;   // v_g, normalised (negative while opening)
  double synergy = 0.0;   // v_g / v_a
};

// The synergy curve of one episode from its 25 Hz command: velocities[k] (m/s), widths[k] (m)
// and distances[k] (m) at times[k] (s, increasing). Sample k uses the width change
// widths[k] - widths[k-1] over times[k] - times[k-1] (the first sample has no change: v_g = 0).
// Samples where the arm's normalised speed is below min_arm_speed are left out. Throws
// ConfigError if the vectors' sizes differ or a normalisation field is bad.
std::vector<SynergySample> synergy_curve(const std::vector<double>& times,
                                         const std::vector<Eigen::Vector3d>& velocities,
                                         const std::vector<double>& widths,
                                         const std::vector<double>& distances,
                                         const SynergyNormalization& normalization);

// Spearman's rank correlation of x and y (average ranks for ties). NaN when there are fewer than
// 3 pairs or either has no spread (all ranks equal). Throws ConfigError if the sizes differ.
double spearman(const std::vector<double>& x, const std::vector<double>& y);

// Median (mean of the middle two for an even count) and mean of the finite values; NaN if none.
double median(std::vector<double> values);
double mean(const std::vector<double>& values);

// Sum of |p[k] - p[k-1]| (m).
double path_length(const std::vector<Eigen::Vector3d>& positions);

// The largest acceleration and jerk norms of a velocity signal fed one sample at a time, with the
// same definitions as control::MotionLimiter: a_k = (v_k - v_{k-1}) / dt_k (from rest: v_{-1} =
// 0, a_{-1} = 0), jerk_k = |a_k - a_{k-1}| / dt_k.
class MotionPeaks {
 public:
  // `dt`: s, > 0 (a non-positive or non-finite dt is ignored: the sample is dropped).
  void add(const Eigen::Vector3d& velocity, double dt);
  double peak_acceleration() const { return peak_accel_; }  // m/s^2
  double peak_jerk() const { return peak_jerk_; }           // m/s^3
  double peak_speed() const { return peak_speed_; }         // m/s
  std::size_t samples() const { return samples_; }

 private:
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_ = Eigen::Vector3d::Zero();
  double peak_accel_ = 0.0, peak_jerk_ = 0.0, peak_speed_ = 0.0;
  std::size_t samples_ = 0;
};

}  // namespace seegrasp::eval
