#pragma once
// The metrics post-processing of one episode (docs/evaluation.md, "Metrics"): from the approach's
// 25 Hz trace to the synergy curve and its statistics, and to the motion statistics. Pure
// functions of the trace, so a test can feed one it wrote by hand.
//
// Units: m, m/s, s. Threading: pure functions.
#include <Eigen/Core>
#include <vector>

#include "seegrasp/eval/episode_result.hpp"
#include "seegrasp/eval/metrics.hpp"

namespace seegrasp::eval {

// What the approach's control ticks recorded.
struct ApproachTrace {
  std::vector<double> times;                 // s, increasing
  std::vector<Eigen::Vector3d> positions;    // m, base frame: the camera's origin
  std::vector<Eigen::Vector3d> commands;     // m/s, camera frame: the Controller's output
  std::vector<double> widths;                // m, commanded
  std::vector<double> distances;             // m, to the grasp pose
  void reserve(std::size_t ticks);
  void add(double time, const Eigen::Vector3d& position, const Eigen::Vector3d& command,
           double width, double distance);
};

// Fills result.synergy, synergy_rank_correlation, synergy_max_far, synergy_mean_near,
// path_length, peak_accel_arm and peak_jerk_arm from `trace` (`period`: s, its tick), and the
// command peaks from `command_peaks` (the 1 kHz output's). Throws ConfigError for a bad
// normalisation.
void compute_trace_metrics(const ApproachTrace& trace, const SynergyNormalization& normalization,
                           double period, const MotionPeaks& command_peaks,
                           EpisodeResult& result);

}  // namespace seegrasp::eval
