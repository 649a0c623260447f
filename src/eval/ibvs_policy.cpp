#include "seegrasp/eval/ibvs_policy.hpp"

#include <cmath>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::eval {

void IbvsConfig::validate() const {
  constexpr const char* where = "IbvsConfig";
  check::positive(where, "gain_at_infinity", gain_at_infinity);
  check::positive(where, "gain_at_zero", gain_at_zero);
  if (!(gain_at_zero > gain_at_infinity)) {
    check::fail(where, "gain_at_zero", gain_at_zero,
                "> gain_at_infinity = " + std::to_string(gain_at_infinity));
  }
  check::positive(where, "gain_slope", gain_slope);
  check::positive(where, "max_speed", max_speed);
  check::non_negative(where, "close_tolerance", close_tolerance);
}

double IbvsConfig::gain(double error_norm) const {
  // lambda(0) = l0, lambda(inf) = linf, lambda'(0) = -slope.
  const double span = gain_at_zero - gain_at_infinity;
  return span * std::exp(-gain_slope * error_norm / span) + gain_at_infinity;
}

IbvsPolicy::IbvsPolicy(const vision::IconicConfig& input, double fov_deg, double ball_radius,
                       const IbvsConfig& config, const vision::TargetImageConfig& target,
                       double open_fraction)
    : input_(input),
      config_(config),
      ball_radius_(ball_radius),
      features_(input.size, fov_deg, target),
      open_fraction_(open_fraction) {
  check::in_range("IbvsPolicy", "open_fraction", open_fraction, 0.0, 1.0);
  input_.validate();
  config_.validate();
  target.validate();
  if (input_.channels != 1) {
    check::fail("IbvsPolicy", "input.channels", input_.channels, "1 (a gray iconic image)");
  }
  // fov_deg was checked by features_ (DiscFeatures).
  check::positive("IbvsPolicy", "ball_radius", ball_radius);
}

nn::LabelNormalization IbvsPolicy::label_normalization() const {
  const double m = config_.max_speed;
  return nn::LabelNormalization{{-m, -m, -m, 0.0}, {m, m, m, 1.0}};
}

void IbvsPolicy::set_target(const cv::Mat& target) {
  if (target.type() != CV_8UC1 || target.rows != input_.size || target.cols != input_.size) {
    throw ConfigError("IbvsPolicy::set_target: expected a " + std::to_string(input_.size) + "x" +
                      std::to_string(input_.size) + " CV_8UC1 image");
  }
  // s* is the fixed target disc's (0, 0, rho*), set at construction from the same config.
}

Eigen::Matrix3d ibvs_interaction_matrix(const Eigen::Vector3d& s, double z) {
  Eigen::Matrix3d l;
  l << -1.0 / z, 0.0, s.x() / z,  //
      0.0, -1.0 / z, s.y() / z,   //
      0.0, 0.0, s.z() / z;
  return l;
}

double ibvs_depth(double radius, double rho) {
  // rho = tan(asin(R / Z)) for a sphere on the optical axis.
  return radius * std::sqrt(1.0 + rho * rho) / rho;
}

std::array<float, 4> IbvsPolicy::predict(const cv::Mat& current) {
  velocity_.setZero();
  error_.setZero();
  const std::optional<Eigen::Vector3d> s = features_.features(current);
  if (s) {
    const double x = s->x(), y = s->y(), rho = s->z();
    const double z = ibvs_depth(ball_radius_, rho);
    error_ = features_.error(*s);
    const double lambda = config_.gain(error_.norm());
    // v = -lambda L^-1 e with L upper triangular (see the header): back substitution.
    const double vz = -lambda * z * error_.z() / rho;
    velocity_ = Eigen::Vector3d(lambda * z * error_.x() + x * vz,
                                lambda * z * error_.y() + y * vz, vz);
    if (!velocity_.allFinite()) velocity_.setZero();
    const double speed = velocity_.norm();
    if (speed > config_.max_speed) velocity_ *= config_.max_speed / speed;
  }
  // Held open (or pre-shaped) until the error first comes inside the tolerance; without one the
  // Controller closes it once the speed falls below stop_speed.
  if (config_.close_tolerance > 0 && s && error_.norm() < config_.close_tolerance) {
    closing_ = true;
  }
  last_ = label_normalization().to_normalized(
      {velocity_.x(), velocity_.y(), velocity_.z(), closing_ ? 0.0 : open_fraction_});
  return last_;
}

}  // namespace seegrasp::eval
