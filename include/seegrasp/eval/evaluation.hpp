#pragma once
// Many episodes of one configuration, in parallel, and their aggregate (docs/evaluation.md).
//
//   eval::Evaluation e = eval::evaluate(config);
//   eval::write_json(e, "static.json");      // atomically
//
// Episodes 0..N-1 are spread over config.threads workers (each with its own EpisodeRunner, hence
// World and Controller) and stored by index, so the result -- and its JSON, which has no wall
// times in it -- does not depend on the thread count.
//
// Threading: call from one thread; it starts and joins its own workers.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/eval/episode_result.hpp"
#include "seegrasp/eval/episode_runner.hpp"
#include "seegrasp/eval/eval_config.hpp"

namespace seegrasp::eval {

// Whether an episode ended with the arm stopped at the target: Converged, or (precision
// protocol) at standstill. The paper's gamma and e_w are read there.
bool reached_target(const EpisodeResult& e);

struct Aggregate {
  int episodes = 0;
  int successes = 0;
  double success_rate = 0.0;                 // successes / episodes
  double gamma_mean = kNaN;                  // m/s, over episodes with a value
  double gamma_median = kNaN;                // m/s
  double ew_mean = kNaN;                     // normalised, signed
  double ew_abs_mean = kNaN;                 // |e_w|
  // The paper's gamma and e_w are defined at the target: over the episodes that reached it (the
  // arm stopped there: Converged, or the precision protocol's standstill), with the others
  // counted beside them as failures, so one episode that ended in the table does not make the
  // mean of the other 39.
  int at_target = 0;                       // episodes that reached the target
  int not_at_target = 0;                   // episodes that ran but did not
  double gamma_at_target_mean = kNaN;      // m/s
  double gamma_at_target_median = kNaN;    // m/s
  double gamma_at_target_p90 = kNaN;       // m/s
  double ew_abs_at_target_mean = kNaN;     // |e_w|
  double ew_abs_at_target_median = kNaN;
  double ew_abs_at_target_p90 = kNaN;
  // rad/s, |yaw rate| at the target, a model with a yaw output (NaN otherwise)
  double yaw_rate_abs_at_target_median = kNaN;
  double yaw_rate_abs_at_target_p90 = kNaN;
  double final_error_mm_median = kNaN;       // mm, all episodes that ran
  double final_error_mm_mean = kNaN;
  double final_error_mm_p90 = kNaN;
  double time_to_converge_s_median = kNaN;   // s, episodes that converged
  double time_to_grasp_s_median = kNaN;      // s, successful episodes
  double time_to_grasp_s_p10 = kNaN, time_to_grasp_s_p90 = kNaN;
  // ---- the physical grasp (NaN with the virtual gripper) ----
  bool physical = false;
  double lift_success_rate = kNaN;             // lifted / episodes (= success_rate)
  double knocked_rate = kNaN;                  // pushed > knock_distance before the grasp closed
  double collision_reflex_rate = kNaN;  // stopped by the contact reflex (0 without the reflex)
  double time_to_lift_s_median = kNaN;         // s, lifted episodes
  double time_to_lift_s_p10 = kNaN, time_to_lift_s_p90 = kNaN;
  double displacement_before_grasp_mm_median = kNaN;  // mm, episodes that ran
  double displacement_before_grasp_mm_p90 = kNaN;
  double grasp_force_n_median = kNaN;          // N, smaller pad force at the hold's end (held)
  // N, each episode's largest contact force before the grasp was triggered (episodes that ran).
  double contact_force_before_grasp_n_median = kNaN;
  double contact_force_before_grasp_n_p90 = kNaN;
  double contact_force_before_grasp_n_max = kNaN;
  // Clutter: episodes with a neighbour moved > ClutterConfig::disturbed_distance, over the
  // episodes that had neighbours (NaN without any).
  double neighbour_disturbed_rate = kNaN;
  // Per object shape (when the episodes have several): shape -> (episodes, successes).
  struct PerObject {
    std::string shape;
    int episodes = 0;
    int successes = 0;
  };
  std::vector<PerObject> per_object;
  // Per size bin (EpisodeResult::size_bin), in size order: success by object size.
  struct PerSize {
    double size_min = 0.0, size_max = 0.0;  // m
    int episodes = 0;
    int successes = 0;
  };
  std::vector<PerSize> per_size;
  double grasp_distance_mm_mean = kNaN;      // mm: the stopping distance (FOV experiment)
  double path_length_m_mean = kNaN;
  double peak_accel_command_max = kNaN;      // m/s^2 over all episodes
  double peak_jerk_command_max = kNaN;       // m/s^3
  double peak_accel_arm_median = kNaN;       // m/s^2
  double peak_jerk_arm_median = kNaN;        // m/s^3
  // Synergy: per-episode Spearman(s, distance) averaged, and over all samples pooled.
  double synergy_rank_correlation_mean = kNaN;
  double synergy_rank_correlation_pooled = kNaN;
  double synergy_max_far = kNaN;             // the largest far-away synergy of any episode
  double synergy_mean_near = kNaN;           // mean over episodes of the near synergy
  std::vector<std::pair<std::string, int>> outcomes;  // outcome name -> count
};

struct Evaluation {
  EvalConfig config;
  std::vector<EpisodeResult> episodes;  // by index
  Aggregate aggregate;
  double wall_s = 0.0;  // not part of the JSON (it would make reruns differ)
  // EvaluateOptions::cancel stopped the run before every episode had run: the episodes not run
  // are default values and the aggregate is empty; nothing to report.
  bool cancelled = false;
};

struct EvaluateOptions {
  // Keep each episode's 25 Hz trace (for figures). Costs ~200 bytes per tick.
  bool keep_traces = false;
  // Called from the calling thread after each finished episode (done, total).
  std::function<void(int done, int total)> on_progress;
  // Called in the worker thread before episode `index` runs, with the options it will run with
  // (keep_trace already set): to attach an observer or a policy of one's own to that episode.
  // Must be thread-safe across different indices.
  std::function<void(std::uint64_t index, EpisodeOptions& options)> prepare_episode{};
  // When it becomes true (set from a signal handler, say), no further episode starts; evaluate()
  // returns once the running ones have finished, with Evaluation::cancelled.
  const std::atomic<bool>* cancel = nullptr;
};

// Runs config.episodes episodes. Throws ConfigError (bad config), FileError/FormatError (model),
// Error (the sampler finds no start).
Evaluation evaluate(const EvalConfig& config, const EvaluateOptions& options = {});

// The aggregate of some episodes.
Aggregate aggregate(const std::vector<EpisodeResult>& episodes);

// JSON text: "config", the aggregate's fields at the top level (episodes, success_rate,
// gamma_mean (m/s), ew_mean, final_error_mm_median, time_to_converge_s_median, ...) and
// "per_episode" rows. Deterministic. NaN values are null.
std::string to_json(const Evaluation& evaluation);
// The value of a sweep's parameter in `config`: "tilt_deg", "target_speed" (m/s) or
// "noise_scale" (PerceptionConfig::noise_scale). Throws ConfigError for another name.
double sweep_value(const EvalConfig& config, const std::string& parameter);

// Several evaluations of a sweep (tilt, target speed or noise scale): {"sweep_parameter",
// "sweep": [...]} with each point's aggregate and episodes, plus the pooled aggregate at the top
// level.
std::string sweep_to_json(const std::vector<Evaluation>& points, const std::string& parameter);

// Writes text atomically. Throws FileError naming the path.
void write_json(const std::filesystem::path& path, const std::string& text);

// The aggregate back from to_json()'s text (its top-level fields; null = NaN), e.g. to report on
// evaluations run earlier. Outcomes in name order. Throws FormatError naming `source` for text
// that is not an evaluation or a field of the wrong type.
Aggregate aggregate_from_json(std::string_view text, std::string_view source);

}  // namespace seegrasp::eval
