#include "seegrasp/eval/episode_metrics.hpp"

#include <algorithm>
#include <cmath>

namespace seegrasp::eval {

void ApproachTrace::reserve(std::size_t ticks) {
  times.reserve(ticks);
  positions.reserve(ticks);
  commands.reserve(ticks);
  widths.reserve(ticks);
  distances.reserve(ticks);
}

void ApproachTrace::add(double time, const Eigen::Vector3d& position,
                        const Eigen::Vector3d& command, double width, double distance) {
  times.push_back(time);
  positions.push_back(position);
  commands.push_back(command);
  widths.push_back(width);
  distances.push_back(distance);
}

void compute_trace_metrics(const ApproachTrace& trace, const SynergyNormalization& normalization,
                           double period, const MotionPeaks& command_peaks,
                           EpisodeResult& r) {
  r.synergy =
      synergy_curve(trace.times, trace.commands, trace.widths, trace.distances, normalization);
  std::vector<double> s, d;
  double far_max = kNaN, near_sum = 0;
  int near_count = 0;
  for (const SynergySample& x : r.synergy) {
    s.push_back(x.synergy);
    d.push_back(x.distance);
    if (x.distance > kSynergyNearDistance) {
      far_max = std::isnan(far_max) ? x.synergy : std::max(far_max, x.synergy);
    } else {
      near_sum += x.synergy;
      ++near_count;
    }
  }
  r.synergy_rank_correlation = spearman(s, d);
  r.synergy_max_far = far_max;
  r.synergy_mean_near = near_count > 0 ? near_sum / near_count : kNaN;
  r.path_length = path_length(trace.positions);
  r.peak_accel_command = command_peaks.peak_acceleration();
  r.peak_jerk_command = command_peaks.peak_jerk();
  r.peak_speed_command = command_peaks.peak_speed();
  MotionPeaks arm;
  for (std::size_t k = 1; k < trace.positions.size(); ++k) {
    arm.add((trace.positions[k] - trace.positions[k - 1]) / period, period);
  }
  r.peak_accel_arm = arm.peak_acceleration();
  r.peak_jerk_arm = arm.peak_jerk();
}

}  // namespace seegrasp::eval
