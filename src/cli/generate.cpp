// `seegrasp generate`: expert demonstrations in simulation -> a seegrasp dataset (docs/expert.md,
// docs/dataset.md). A thin shell over expert::generate_dataset: options -> GeneratorConfig, a
// progress bar, SIGINT/SIGTERM turned into a clean stop, a summary and an optional JSON report.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "vocabulary.hpp"
#include "whole_number.hpp"
#include "mpi_launch.hpp"
#include "number_list.hpp"
#include "stop_request.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/core/resource_usage.hpp"
#include "seegrasp/expert/dataset_generation.hpp"
#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/expert/sharded_generation.hpp"
#if defined(SEEGRASP_HAVE_PARALLEL)
#include "seegrasp/parallel/communicator.hpp"
#endif
#if defined(SEEGRASP_HAVE_NN)
#include "seegrasp/nn/architecture.hpp"
#endif

namespace seegrasp::cli {
namespace {

struct GenerateOptions {
  std::filesystem::path dataset;  // the file to write
  std::uint64_t pairs = 0;
  std::uint64_t seed = 0;
  std::string preset = "quick";
  int image_size = 0;  // 0: the preset's
  int channels = 0;    // 0: the preset's
  double fov_deg = 70.0;
  std::string ball_radius;  // "MIN,MAX" in m; empty: the default 0.025,0.035
  std::string objects = "sphere";
  std::string mode = "consistent";
  bool no_noise = false;
  std::string detection_noise;  // empty: the default (training), or --no-noise
  std::string fov_range;        // "MIN,MAX" deg; empty: --fov for every demonstration
  bool robust = false;
  bool per_camera_target = false;
  double bracket = expert::GeneratorConfig{}.bracket_reach;
  bool hand_in_view = false;
  bool turn_hand = false;
  std::string iconic;  // empty: disc, ellipse with --turn-hand
  int size_classes = expert::GeneratorConfig{}.size_classes;
  double recovery_fraction = -1.0;  // < 0: the default (RecoveryStartsConfig)
  double funnel = expert::ExpertFieldConfig{}.funnel_slope;
  int threads = 0;
  std::filesystem::path json;
};

struct Preset {
  int size;
  int channels;
};

// The network presets' input (include/seegrasp/nn/architecture.hpp), so that a dataset made with
// --preset X trains the network preset X without options.
Preset preset_image(const std::string& name) {
  if (name != "paper" && name != "quick") {
    throw ConfigError("--preset = \"" + name + "\": expected \"paper\" or \"quick\"");
  }
#if defined(SEEGRASP_HAVE_NN)
  const nn::Architecture a = nn::Architecture::preset(name);
  return {a.input_size, a.input_channels()};
#else
  return name == "paper" ? Preset{224, 3} : Preset{96, 1};
#endif
}

// "MIN,MAX" (m) -> the two radii.
std::pair<double, double> parse_radius_range(const std::string& text) {
  const std::size_t comma = text.find(',');
  auto fail = [&](const std::string& why) -> std::pair<double, double> {
    throw ConfigError("--ball-radius = \"" + text + "\": " + why +
                      " (expected MIN,MAX in metres, e.g. 0.025,0.035)");
  };
  if (comma == std::string::npos) return fail("no comma");
  double lo = 0, hi = 0;
  try {
    std::size_t used_lo = 0, used_hi = 0;
    const std::string a = text.substr(0, comma), b = text.substr(comma + 1);
    lo = std::stod(a, &used_lo);
    hi = std::stod(b, &used_hi);
    if (used_lo != a.size() || used_hi != b.size()) return fail("not two numbers");
  } catch (const std::logic_error&) {
    return fail("not two numbers");
  }
  if (!(lo > 0) || !std::isfinite(hi)) return fail("radii must be finite and > 0");
  if (hi < lo) return fail("MAX is smaller than MIN");
  return {lo, hi};
}

expert::GeneratorConfig make_config(const GenerateOptions& o) {
  expert::GeneratorConfig config;
  const Preset preset = preset_image(o.preset);
  config.image.size = o.image_size != 0 ? o.image_size : preset.size;
  config.image.channels = o.channels != 0 ? o.channels : preset.channels;
  if (config.image.channels != 1 && config.image.channels != 3) {
    throw ConfigError("--channels = " + std::to_string(config.image.channels) +
                      ": expected 1 (gray) or 3 (RGB)");
  }
  if (config.image.size < 8 || config.image.size > 4096) {
    throw ConfigError("--image-size = " + std::to_string(config.image.size) +
                      ": expected an integer in [8, 4096] px");
  }
  // The mask is rendered at the recorded size: no resampling between camera and iconic image.
  config.world.camera.resolution = config.image.size;
  if (!(std::isfinite(o.fov_deg) && o.fov_deg > 0 && o.fov_deg < 180)) {
    std::ostringstream out;
    out << "--fov = " << o.fov_deg << ": expected degrees in (0, 180), e.g. 70";
    throw ConfigError(out.str());
  }
  config.world.camera.fov_deg = o.fov_deg;
  if (!o.ball_radius.empty()) {
    const auto [lo, hi] = parse_radius_range(o.ball_radius);
    // Refused by validate() below if the widest object would not fit the Franka Hand's 80 mm.
    config.object.radius_min = lo;
    config.object.radius_max = hi;
  }
  config.object.shapes = sim::parse_shape_list(o.objects, "--objects");
  config.mode = expert::parse_expert_mode(o.mode, "--mode");
  if (o.robust) {
    // The robust-training recipe (docs/perception.md): the camera's FOV drawn per demonstration,
    // each with its own camera's target, and the training noise; explicit options still
    // override it. (The heavier "robust" noise base trained worse models: docs/perception.md.)
    config.fov_range_deg = {60.0, 140.0};
    config.per_camera_target = true;
  }
  if (o.no_noise && !o.detection_noise.empty()) {
    throw ConfigError("--no-noise and --detection-noise: give one");
  }
  if (o.no_noise) config.noise = vision::DetectionNoiseConfig::none();
  if (!o.detection_noise.empty()) {
    config.noise = vision::parse_detection_noise(o.detection_noise, "--detection-noise");
  }
  if (!o.fov_range.empty()) {
    const std::vector<double> v = parse_number_list(o.fov_range, "--fov-range");
    if (v.size() != 2 || !(v[0] >= 20 && v[0] <= v[1] && v[1] <= 170)) {
      throw ConfigError("--fov-range = \"" + o.fov_range +
                        "\": expected MIN,MAX in degrees, 20 <= MIN <= MAX <= 170, e.g. 60,140");
    }
    config.fov_range_deg = {v[0], v[1]};
  }
  if (o.per_camera_target) config.per_camera_target = true;
  config.bracket_reach = o.bracket;
  if (o.hand_in_view) config.world.hand_in_view = true;
  config.size_classes = o.size_classes;
  if (o.recovery_fraction >= 0.0) config.recovery.fraction = o.recovery_fraction;
  config.field.funnel_slope = o.funnel;
  config.turn_hand = o.turn_hand;
  if (o.turn_hand && o.detection_noise.empty()) {
    // A detector that reports boxes cannot show the grasp axis; a model that turns the hand
    // runs on a mask detector (exact or hsv), so its training noise has no box detections.
    config.noise.box_probability = 0.0;
  }
  // The ellipse is what lets a network see the grasp axis it is to turn to.
  config.image.shape = o.iconic.empty() ? (o.turn_hand ? vision::IconicShape::Ellipse
                                                       : vision::IconicShape::Disc)
                                        : vision::parse_iconic_shape(o.iconic, "--iconic");
  config.validate();
  return config;
}

// What the summary adds for a run over several ranks.
struct RanksReport {
  int rank = 0;
  int ranks = 1;
  double merge_s = 0.0;
};

#if defined(SEEGRASP_HAVE_PARALLEL)
// `mpirun -np N seegrasp generate`: every rank makes its shard (demos rank, rank + N, ...), rank 0
// merges them into --dataset (expert/sharded_generation.hpp) and removes them.
expert::GenerationStats generate_mpi(const GenerateOptions& o,
                                     const expert::GeneratorConfig& config,
                                     expert::GenerationOptions go, RanksReport& report) {
  parallel::Communicator world;
  const int rank = world.rank(), ranks = world.ranks();
  report.rank = rank;
  report.ranks = ranks;
  go.threads = threads_per_rank(o.threads, world.local_ranks());
  const auto start = std::chrono::steady_clock::now();
  if (rank != 0) go.on_progress = nullptr;
  expert::ShardExchange exchange{
      .rank = rank,
      .ranks = ranks,
      .allgather = [&](const std::vector<std::uint64_t>& mine) { return world.allgather(mine); }};
  expert::ShardResult shard;
  try {
    shard = expert::generate_shard(o.dataset, config, go, exchange);
  } catch (const std::exception& e) {
    // Failures seen by the exchange end every rank in step; one before it (a shard this rank
    // cannot create) would leave the others waiting: end the job.
    std::fprintf(stderr, "seegrasp: error (rank %d of %d): %s\n", rank, ranks, e.what());
    std::fflush(stderr);
    expert::remove_shards(o.dataset, ranks);
    world.abort(1);
  }
  expert::GenerationStats stats = shard.stats;
  if (stats.cancelled) return stats;
  // The dataset's statistics: sums over the ranks' demos below K. This is also the barrier
  // after which every shard is complete under its final name.
  std::uint64_t sums[9] = {stats.pairs, stats.demos, stats.discarded_demos,
                           stats.unconverged_demos, stats.start_attempts, stats.clipped_labels,
                           stats.noisy_frames, stats.undetected_frames, 0};
  world.sum(sums);
  std::uint64_t extremes[2] = {~std::uint64_t{0} - (stats.min_samples_per_demo == 0
                                                         ? ~std::uint64_t{0}
                                                         : stats.min_samples_per_demo),
                               stats.max_samples_per_demo};
  world.max(extremes);
  std::string merge_error;
  if (rank == 0) {
    std::fprintf(stderr, "generate: %d ranks x %d threads made %llu demos; merging into %s\n",
                 ranks, go.threads, static_cast<unsigned long long>(shard.demos_needed),
                 o.dataset.c_str());
    std::vector<std::filesystem::path> paths;
    for (int r = 0; r < ranks; ++r) paths.push_back(expert::shard_path(o.dataset, r, ranks));
    try {
      report.merge_s = expert::merge_shards(o.dataset, config, go, paths, shard.demos_needed).seconds;
    } catch (const std::exception& e) {
      merge_error = e.what();
    }
    expert::remove_shards(o.dataset, ranks);
  }
  std::uint64_t failed[1] = {merge_error.empty() ? 0u : 1u};
  world.sum(failed);
  if (failed[0] != 0) {
    if (rank == 0) throw Error(merge_error);
    throw Error("generate: rank 0 could not merge the shards (its message is above)");
  }
  if (rank != 0) return stats;  // rank 0 prints the summary and writes the report
  stats.pairs = sums[0];
  stats.demos = sums[1];
  stats.discarded_demos = sums[2];
  stats.unconverged_demos = sums[3];
  stats.start_attempts = sums[4];
  stats.clipped_labels = sums[5];
  stats.noisy_frames = sums[6];
  stats.undetected_frames = sums[7];
  stats.min_samples_per_demo = ~std::uint64_t{0} - extremes[0];
  stats.max_samples_per_demo = extremes[1];
  stats.threads = go.threads;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stats.pairs_per_s = stats.seconds > 0 ? double(stats.pairs) / stats.seconds : 0.0;
  return stats;
}
#endif

expert::GenerationStats generate(const GenerateOptions& o, const expert::GeneratorConfig& config,
                                 RanksReport& ranks) {
  [[maybe_unused]] const bool mpi = launcher_ranks() > 1;
  Progress progress("generate", o.pairs, "pairs", launcher_rank() == 0 ? stderr : nullptr);
  expert::GenerationOptions go;
  go.pairs = o.pairs;
  go.seed = o.seed;
  go.threads = o.threads;
  go.cancel = &stop_requested();
  go.on_progress = [&](const expert::GenerationProgress& p) {
    progress.update(p.pairs, std::to_string(p.demos) + " demos");
  };
  const StopSignals signals;
  expert::GenerationStats stats;
#if defined(SEEGRASP_HAVE_PARALLEL)
  if (mpi) {
    stats = generate_mpi(o, config, go, ranks);
  } else {
    stats = expert::generate_dataset(o.dataset, config, go);
  }
#else
  stats = expert::generate_dataset(o.dataset, config, go);
#endif
  if (!stats.cancelled) progress.finish(std::to_string(stats.demos) + " demos");
  return stats;
}

// Nothing was written; main() (or the embedding program) then stops as the request asks.
[[noreturn]] void report_the_interruption(const GenerateOptions& o,
                                          const expert::GenerationStats& stats,
                                          const RanksReport& ranks) {
  if (ranks.rank == 0) {
    std::fprintf(stderr,
                 "\nseegrasp generate: interrupted after %llu pairs; nothing was written to %s "
                 "(run the command again to start over)\n",
                 static_cast<unsigned long long>(stats.pairs), o.dataset.c_str());
  }
  std::fflush(nullptr);
  throw_interrupted("generate: interrupted, nothing written");
}

void print_summary(const GenerateOptions& o, const expert::GeneratorConfig& config,
                   const expert::GenerationStats& stats, double rss_mib) {
  char fov_text[64];
  if (config.fov_drawn()) {
    std::snprintf(fov_text, sizeof fov_text, "%.1f-%.1f (drawn per demonstration)",
                  config.fov_range_deg[0], config.fov_range_deg[1]);
  } else {
    std::snprintf(fov_text, sizeof fov_text, "%.1f", config.world.camera.fov_deg);
  }
  std::printf(
      "%s: %llu pairs in %llu demos (%llu..%llu samples each), %.1f s, %.0f pairs/s, %d threads\n"
      "  image %dx%dx%d, mode %s, seed %llu, fov %s deg, ball radius %.3f..%.3f m\n"
      "  start draws %llu, unconverged %llu, noisy frames %llu, labels clipped %llu, "
      "peak RSS %.0f MiB\n",
      o.dataset.c_str(), static_cast<unsigned long long>(stats.pairs),
      static_cast<unsigned long long>(stats.demos),
      static_cast<unsigned long long>(stats.min_samples_per_demo),
      static_cast<unsigned long long>(stats.max_samples_per_demo), stats.seconds,
      stats.pairs_per_s, stats.threads, config.image.size, config.image.size,
      config.image.channels, std::string(expert::expert_mode_name(config.mode)).c_str(),
      static_cast<unsigned long long>(o.seed), fov_text,
      config.object.radius_min, config.object.radius_max,
      static_cast<unsigned long long>(stats.start_attempts),
      static_cast<unsigned long long>(stats.unconverged_demos),
      static_cast<unsigned long long>(stats.noisy_frames),
      static_cast<unsigned long long>(stats.clipped_labels), rss_mib);
}

nlohmann::json report_json(const GenerateOptions& o, const expert::GeneratorConfig& config,
                           const expert::GenerationStats& stats, const RanksReport& ranks,
                           double rss_mib) {
  return {
      {"dataset", o.dataset.string()},
      {"pairs", stats.pairs},
      {"pairs_requested", o.pairs},
      {"demos", stats.demos},
      {"seconds", stats.seconds},
      {"pairs_per_s", stats.pairs_per_s},
      {"threads", stats.threads},
      {"seed", o.seed},
      {"mode", std::string(expert::expert_mode_name(config.mode))},
      {"image", {{"size", config.image.size}, {"channels", config.image.channels}}},
      {"fov_deg", config.world.camera.fov_deg},
      {"fov_range_deg",
       config.fov_drawn()
           ? nlohmann::json::array({config.fov_range_deg[0], config.fov_range_deg[1]})
           : nlohmann::json(nullptr)},
      {"ball_radius_m", {config.object.radius_min, config.object.radius_max}},
      {"objects", o.objects},
      {"samples_per_demo",
       {{"min", stats.min_samples_per_demo}, {"max", stats.max_samples_per_demo}}},
      {"start_attempts", stats.start_attempts},
      {"unconverged_demos", stats.unconverged_demos},
      {"discarded_demos", stats.discarded_demos},
      {"noisy_frames", stats.noisy_frames},
      {"undetected_frames", stats.undetected_frames},
      {"clipped_labels", stats.clipped_labels},
      {"peak_rss_mib", rss_mib},
      {"ranks", ranks.ranks},
      {"merge_seconds", ranks.merge_s}};
}

void run_generate(const GenerateOptions& o) {
  if (o.pairs < 1) throw ConfigError("--pairs = 0: expected at least 1 sample");
#if !defined(SEEGRASP_HAVE_PARALLEL)
  refuse_mpi_launch("generate");
#endif
  const expert::GeneratorConfig config = make_config(o);
  check_output_path(o.dataset, "--dataset");
  if (!o.json.empty()) check_output_path(o.json, "--json");

  RanksReport ranks;
  const expert::GenerationStats stats = generate(o, config, ranks);
  if (stats.cancelled) report_the_interruption(o, stats, ranks);
  if (ranks.rank != 0) return;  // rank 0 speaks for the job
  const double rss_mib = peak_rss_mib();
  print_summary(o, config, stats, rss_mib);
  if (!o.json.empty()) {
    write_json_output(o.json, report_json(o, config, stats, ranks, rss_mib).dump(2) + "\n");
  }
}

}  // namespace

void add_generate_command(CLI::App& app) {
  auto o = std::make_shared<GenerateOptions>();
  auto* cmd = app.add_subcommand(
      "generate",
      "Make expert demonstrations in simulation and write them as a dataset (HDF5, "
      "docs/dataset.md). Ctrl-C stops cleanly: nothing is left under --dataset. Under `mpirun -np "
      "N` (a build with MPI) each rank makes every N-th demonstration into a shard beside --dataset "
      "and rank 0 merges them into the file one process would write (docs/scaling.md)");
  cmd->add_option("--dataset", o->dataset, "Dataset file to write (replaced atomically)")
      ->required();
  cmd->add_option("--pairs", o->pairs,
                  "At least this many (image, label) samples; whole demonstrations")
      ->required()
      ->check(whole_number(1, expert::kMaxPairs));
  cmd->add_option("--seed", o->seed, "Seed of every random draw (default 0)")->check(seed_number());
  cmd->add_option("--preset", o->preset,
                  "Image format of a network preset: quick = 96 px gray, paper = 224 px RGB "
                  "(default quick)");
  cmd->add_option("--image-size", o->image_size,
                  "Image side in px, overrides the preset (8..4096)");
  cmd->add_option("--channels", o->channels, "1 (gray) or 3 (RGB), overrides the preset");
  cmd->add_option("--fov", o->fov_deg, "Camera field of view across the image, deg (default 70)");
  cmd->add_option("--ball-radius", o->ball_radius,
                  "Object size range MIN,MAX in m: the ball's radius, the size the other shapes "
                  "are scaled by (default 0.025,0.035: the widest object, 70 mm, leaves 5 mm on "
                  "each side of the Franka Hand's 80 mm; wider is refused)");
  cmd->add_option("--objects", o->objects,
                  "Shapes of the demonstrations' objects, drawn per demonstration: a comma list "
                  "of sphere, apple, cylinder, box, lying-cylinder, or mix = the first four (default "
                  "sphere)");
  cmd->add_option("--mode", o->mode,
                  "consistent (labels a function of the relative pose; default) or "
                  "paper-literal (fixed-duration Eq. 2; violates same image -> same label)");
  cmd->add_flag("--no-noise", o->no_noise,
                "Exact detections: no mask jitter, finger occlusion or detector boxes");
  cmd->add_option("--detection-noise", o->detection_noise,
                  "Detection noise on the recorded images, as seegrasp eval's option: "
                  "comma-separated NAME=VALUE and bases none|training|robust (default training)");
  cmd->add_option("--fov-range", o->fov_range,
                  "Draw each demonstration's camera FOV uniformly in MIN,MAX deg (its images "
                  "follow, and with a fixed target its grasp distance too), so one model serves "
                  "several cameras; recorded as env_args fov_range_deg (default: --fov for all)");
  cmd->add_flag("--per-camera-target", o->per_camera_target,
                "With --fov-range: each demonstration's target is its own camera's image of the "
                "object at the --fov camera's grasp distance (one camera mount for every lens; "
                "the disc shrinks as the FOV widens); recorded as env_args per_camera_target");
  cmd->add_option("--bracket", o->bracket,
                  "Camera mount for every demonstration, m behind the TCP (one bracket, as on a "
                  "robot); each demonstration's target is then its size class's disc; 0 = set "
                  "per object to its stopping distance " + default_text(o->bracket))
      ->check(CLI::Range(0.0, 0.3));
  cmd->add_option("--size-classes", o->size_classes,
                  "With --bracket: the size range in this many classes, each with its target "
                  "disc " + default_text(o->size_classes))
      ->check(CLI::Range(1, 100));
  cmd->add_flag("--hand-in-view", o->hand_in_view,
                "The fingers in the camera's view: the images lose what they hide of the object; "
                "recorded as env_args world.hand_in_view (default off)");
  cmd->add_flag("--turn-hand", o->turn_hand,
                "The expert turns the hand about the optical axis to the object's grasp axis "
                "(a box across its narrower side, a lying can across its axis; round objects "
                "not at all) and the dataset records the yaw rate as a fifth label, so the "
                "trained network turns the hand too; implies --iconic ellipse and training noise "
                "without box detections, which show no direction (docs/expert.md; default off)");
  cmd->add_option("--iconic", o->iconic,
                  "What the iconic images draw: disc (the paper's) or ellipse (the silhouette's "
                  "moments where it is at least 1.15 long, so a network can see which way an "
                  "object lies; --turn-hand needs it) (default disc, ellipse with --turn-hand)");
  cmd->add_flag("--robust", o->robust,
                "The robust-training recipe: --fov-range 60,140 --per-camera-target with the "
                "training noise, so one model serves cameras of 60-140 deg; explicit options "
                "override it");
  cmd->add_option("--funnel", o->funnel,
                  "The expert's funnel slope: it aims SLOPE x the lateral error short of the goal "
                  "along the optical axis, so the last part of each approach is along the axis "
                  "(default 0: the straight line; 0.5 is the measured choice, docs/expert.md)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--recovery-fraction", o->recovery_fraction,
                  "Fraction of demonstrations that start near the grasp pose, some past it, so "
                  "the policy learns to come back (default 0.4; 0 = ring starts only)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--threads", o->threads,
                  "Worker threads, each with its own simulator (default 0 = all cores; under "
                  "mpirun the rank's share of them)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--json", o->json,
                  "Also write a JSON report {pairs, demos, seconds, pairs_per_s, ...} here");
  auto retired = std::make_shared<RetiredOptions>(cmd);
  retired->add("--out", "use --dataset FILE (the dataset to write; --out names a run folder)");
  cmd->callback([o, retired] {
    retired->refuse_given();
    run_generate(*o);
  });
}

}  // namespace seegrasp::cli
