#include "seegrasp/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::eval {

double gamma_metric(const Eigen::Vector3d& velocity) { return velocity.norm(); }

double normalized_width_error(double width, double object_width, double max_width) {
  constexpr const char* where = "normalized_width_error";
  check::finite(where, "width", width);
  check::non_negative(where, "object_width", object_width);
  if (!(std::isfinite(max_width) && max_width > object_width)) {
    check::fail(where, "max_width", max_width, "a finite width > object_width");
  }
  return (width - object_width) / (max_width - object_width);
}

void SynergyNormalization::validate() const {
  constexpr const char* where = "SynergyNormalization";
  check::positive(where, "max_speed", max_speed);
  check::positive(where, "max_width_speed", max_width_speed);
  check::positive(where, "min_arm_speed", min_arm_speed);
}

std::vector<SynergySample> synergy_curve(const std::vector<double>& times,
                                         const std::vector<Eigen::Vector3d>& velocities,
                                         const std::vector<double>& widths,
                                         const std::vector<double>& distances,
                                         const SynergyNormalization& normalization) {
  normalization.validate();
  const std::size_t n = times.size();
  if (velocities.size() != n || widths.size() != n || distances.size() != n) {
    std::ostringstream out;
    out << "synergy_curve: sizes differ (times " << n << ", velocities " << velocities.size()
        << ", widths " << widths.size() << ", distances " << distances.size()
        << "): expected equal sizes";
    throw ConfigError(out.str());
  }
  std::vector<SynergySample> curve;
  curve.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    SynergySample s;
    s.time = times[k];
    s.distance = distances[k];
    s.arm = velocities[k].norm() / normalization.max_speed;
    if (k > 0 && times[k] > times[k - 1]) {
      const double closing = -(widths[k] - widths[k - 1]) / (times[k] - times[k - 1]);
      s.gripper = closing / normalization.max_width_speed;
    }
    // At rest the ratio is 0/0 or x/0: no statement about coordination, so no sample.
    if (!(s.arm >= normalization.min_arm_speed) || !std::isfinite(s.gripper)) continue;
    s.synergy = s.gripper / s.arm;
    curve.push_back(s);
  }
  return curve;
}

namespace {

// Ranks 1..n with ties given their average rank.
std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return v[a] < v[b];
  });
  std::vector<double> r(v.size());
  std::size_t i = 0;
  while (i < order.size()) {
    std::size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double average = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) r[order[k]] = average;
    i = j + 1;
  }
  return r;
}

}  // namespace

double spearman(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) {
    throw ConfigError("spearman: x has " + std::to_string(x.size()) + " values, y has " +
                      std::to_string(y.size()) + ": expected equal sizes");
  }
  const std::size_t n = x.size();
  if (n < 3) return std::nan("");
  // Pearson's correlation of the ranks: correct with ties, unlike the 1 - 6 sum d^2 shortcut.
  const std::vector<double> rx = ranks(x), ry = ranks(y);
  const double mean_rank = 0.5 * static_cast<double>(n + 1);
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = rx[i] - mean_rank, b = ry[i] - mean_rank;
    sxy += a * b;
    sxx += a * a;
    syy += b * b;
  }
  if (sxx <= 0 || syy <= 0) return std::nan("");
  return sxy / std::sqrt(sxx * syy);
}

double median(std::vector<double> values) {
  std::erase_if(values, [](double v) { return !std::isfinite(v); });
  if (values.empty()) return std::nan("");
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid),
                   values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower =
      *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

double mean(const std::vector<double>& values) {
  double sum = 0;
  std::size_t count = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    sum += v;
    ++count;
  }
  return count == 0 ? std::nan("") : sum / static_cast<double>(count);
}

double path_length(const std::vector<Eigen::Vector3d>& positions) {
  double length = 0;
  for (std::size_t k = 1; k < positions.size(); ++k) {
    length += (positions[k] - positions[k - 1]).norm();
  }
  return length;
}

void MotionPeaks::add(const Eigen::Vector3d& velocity, double dt) {
  if (!(dt > 0 && std::isfinite(dt)) || !velocity.allFinite()) return;
  const Eigen::Vector3d accel = (velocity - velocity_) / dt;
  peak_accel_ = std::max(peak_accel_, accel.norm());
  peak_jerk_ = std::max(peak_jerk_, (accel - accel_).norm() / dt);
  peak_speed_ = std::max(peak_speed_, velocity.norm());
  velocity_ = velocity;
  accel_ = accel;
  ++samples_;
}

}  // namespace seegrasp::eval
