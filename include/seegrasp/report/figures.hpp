#pragma once
// The paper's figures from evaluation results, as PNGs with the CSV of every series beside them
// (docs/evaluation.md, "Figures"):
//
//   trajectories_3d.png  end-effector (virtual gripper centre) paths in 3D, an orthographic view
//                        (paper Fig. 5 / Fig. 6); balls and their paths marked
//   control_signals.png  vx, vy, vz (tool frame) and the gripper width over time for one episode
//                        (Fig. 7 static / Fig. 8 dynamic)
//   synergy.png          s = v_g / v_a against the distance to the grasp pose (Fig. 11), every
//                        sample and the binned mean, one colour per controller
//   success_vs_<p>.png   success rate against a swept parameter (tilt, target speed)
//
// The evaluations must have been run with EvaluateOptions::keep_traces for the first two.
// Every writer is atomic per file and throws FileError naming the path.
#include <filesystem>
#include <string>
#include <vector>

#include "seegrasp/eval/evaluation.hpp"

namespace seegrasp::report {

// trajectories_3d.{png,csv} and control_signals.{png,csv} (episode `episode` of the evaluation,
// or the first with a trace) into `dir` (created if missing), names prefixed with `prefix`.
// At most `max_paths` trajectories are drawn (all are in the CSV). Returns the files written.
std::vector<std::filesystem::path> write_episode_figures(const eval::Evaluation& evaluation,
                                                         const std::filesystem::path& dir,
                                                         const std::string& prefix = "",
                                                         int max_paths = 16, int episode = 0);

// synergy.{png,csv} for one or more labelled evaluations (e.g. policy and sequential).
std::vector<std::filesystem::path> write_synergy_figure(
    const std::vector<std::pair<std::string, const eval::Evaluation*>>& runs,
    const std::filesystem::path& png);

// success_vs_<parameter>.{png,csv,runs.csv}: one line per labelled sweep; the CSV's "run" column
// indexes the sweeps, whose labels runs.csv gives. `parameter` is "tilt_deg", "noise_scale" or
// "target_speed"; each sweep's points must be in increasing order of it.
std::vector<std::filesystem::path> write_sweep_figure(
    const std::vector<std::pair<std::string, std::vector<const eval::Evaluation*>>>& sweeps,
    const std::string& parameter, const std::filesystem::path& png);

}  // namespace seegrasp::report
