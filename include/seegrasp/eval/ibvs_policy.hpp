#pragma once
// Classic image-based visual servoing (Chaumette & Hutchinson, "Visual servo control I", 2006),
// the textbook alternative to the learned policy: it needs the camera intrinsics and the object's
// size, which the policy does not.
//
// Features: the disc in the iconic image the Controller draws (its coverage-weighted centroid and
// equal-area radius, vision::circle_from_mask), in normalised image coordinates of a pinhole with
// the camera's FOV at the iconic size: s = (x, y, rho), x = (u - c) / f, y = (v - c) / f,
// rho = r / f. Desired: s* = (0, 0, rho*), rho* the target disc's normalised radius.
// Depth: a sphere of radius R seen on-axis at distance Z has rho = tan(asin(R / Z)), so
// Z = R sqrt(1 + rho^2) / rho (the object size enters here).
// Interaction matrix of the translation, from the point model (x = X/Z, dZ/dt = -v_z) and
// rho ~ R / Z:
//        | -1/Z    0    x/Z  |
//   L =  |   0   -1/Z   y/Z  |        ds/dt = L v   (v: camera translation velocity, m/s)
//        |   0     0   rho/Z |
// Control law: v = -lambda L^-1 (s - s*), L^-1 in closed form (L is upper triangular), with
// ViSP's adaptive gain lambda(|e|) = (l0 - linf) exp(-slope |e| / (l0 - linf)) + linf: high gain
// near the goal (a short stop at the paper's 1 mm per tick rule), low far away (no saturation).
// The gripper: held at the width fraction `open_fraction` (1 = fully open; a practitioner
// pre-shapes it to the object's width plus a margin) until the feature error |s - s*| first falls
// inside close_tolerance, then closed (fraction 0), so the hand can close on a moving object on
// the fly; with close_tolerance 0 it closes only when the Controller converges (the textbook
// servo, no arm-gripper synergy).
//
// Threading: one instance per Controller. predict() allocates nothing.
#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <string>

#include "seegrasp/control/policy.hpp"
#include "seegrasp/eval/disc_features.hpp"
#include "seegrasp/eval/records_output.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::eval {

struct IbvsConfig {
  double gain_at_zero = 10.0;      // 1/s, lambda at |e| = 0, > gain_at_infinity
  double gain_at_infinity = 2.0;   // 1/s, lambda for large errors, > 0
  double gain_slope = 60.0;        // 1/s per unit of normalised error: lambda'(0) = -slope, > 0
  double max_speed = 1.0;          // m/s, > 0: whole-vector cap before encoding the output
  // Normalised feature error below which the gripper closes (latched), >= 0; 0 = never (close at
  // convergence). 0.02: about 2 mm across the view or 6 mm along it at the stopping distance.
  double close_tolerance = 0.02;
  // Throws ConfigError naming the field.
  void validate() const;
  // lambda(|e|), 1/s.
  double gain(double error_norm) const;
};

// The interaction matrix L of the translation above for features s = (x, y, rho) at depth
// `depth` (m): ds/dt = L v, v the camera's translation velocity (m/s, camera frame).
Eigen::Matrix3d ibvs_interaction_matrix(const Eigen::Vector3d& features, double depth);

// Depth (m) of a sphere of `radius` whose silhouette has normalised equal-area radius `rho`, seen
// on the optical axis: R sqrt(1 + rho^2) / rho.
double ibvs_depth(double radius, double rho);

class IbvsPolicy final : public control::Policy, public RecordsOutput {
 public:
  // `input`: the iconic image (CV_8UC1 only: channels must be 1). `fov_deg`: the camera's FOV
  // across the square image. `ball_radius`: m, the known object size. Throws ConfigError for
  // bad arguments.
  // `open_fraction`: the width fraction held until closing, in [0, 1].
  IbvsPolicy(const vision::IconicConfig& input, double fov_deg, double ball_radius,
             const IbvsConfig& config = {}, const vision::TargetImageConfig& target = {},
             double open_fraction = 1.0);

  vision::IconicConfig input() const override { return input_; }
  // [-max_speed, max_speed] m/s for the velocity, [0, 1] for the width fraction.
  nn::LabelNormalization label_normalization() const override;
  void set_target(const cv::Mat& target) override;  // checks the type; the target is s*
  // An empty disc gives zero velocity (the Controller reports NoTarget before calling it).
  std::array<float, 4> predict(const cv::Mat& current) override;
  std::string describe() const override { return "ibvs"; }
  const std::array<float, 4>& last_output() const override { return last_; }

  // The last velocity command (m/s, camera frame) and the feature error s - s*.
  const Eigen::Vector3d& last_velocity() const { return velocity_; }
  const Eigen::Vector3d& last_error() const { return error_; }

 private:
  vision::IconicConfig input_;
  IbvsConfig config_;
  double ball_radius_;
  DiscFeatures features_;  // s and s* (the FOV and the target disc)
  double open_fraction_;
  bool closing_ = false;  // the error came inside close_tolerance
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d error_ = Eigen::Vector3d::Zero();
  std::array<float, 4> last_{};
};

}  // namespace seegrasp::eval
