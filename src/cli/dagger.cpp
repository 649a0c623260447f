// `seegrasp dagger`: on-policy data (DAgger) for a trained policy (include/seegrasp/dagger/,
// docs/dagger.md): rounds of rollouts labelled by the expert, appended to the dataset, retraining
// and a held-out evaluation; RUN/rounds.csv and RUN/success_vs_round.png.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "command.hpp"
#include "vocabulary.hpp"
#include "whole_number.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dagger/dagger_run.hpp"
#include "seegrasp/eval/eval_config.hpp"
#include "seegrasp/eval/perception.hpp"
#include "seegrasp/vision/detector_spec.hpp"

namespace seegrasp::cli {
namespace {

namespace fs = std::filesystem;

// Defaults come from DaggerConfig (and its RetrainConfig).
const dagger::DaggerConfig kDefaults;

struct DaggerOptions {
  fs::path model, dataset, out;
  int rounds = kDefaults.rounds;
  int episodes_per_round = kDefaults.episodes_per_round;
  double beta = kDefaults.beta;
  std::uint64_t seed = kDefaults.seed;
  std::string rollouts = dagger::scenario_list_name(dagger::DaggerConfig::default_rollouts());
  std::string evaluation = dagger::scenario_list_name(dagger::DaggerConfig::default_evaluation());
  int eval_episodes = kDefaults.eval_episodes;
  std::uint64_t eval_seed = kDefaults.eval_seed;
  bool feed_forward = kDefaults.feed_forward;
  int max_samples = kDefaults.max_samples_per_episode;
  double valid_fraction = kDefaults.valid_fraction;
  int epochs = kDefaults.retrain.epochs;
  double lr = kDefaults.retrain.learning_rate;
  int lr_step = kDefaults.retrain.lr_step_epochs;
  double lr_gamma = kDefaults.retrain.lr_gamma;
  int batch = kDefaults.retrain.batch_size;
  double max_time = kDefaults.max_time_s;
  double latency = kDefaults.episode.latency_s;
  std::string gripper = "physical";
  // The cell the rollouts and evaluations run in (a bracket model's mount comes from the model).
  bool hand_in_view = kDefaults.episode.hand_in_view;
  std::string camera{eval::camera_name(kDefaults.episode.perception.camera)};
  std::string detector;  // empty: exact, or hsv with --camera rgb (as seegrasp eval)
  std::string mass{eval::mass_model_name(kDefaults.episode.mass_model)};
  std::string objects = "sphere";
  int threads = kDefaults.threads;
  bool resume = false;
};

void run_dagger(const DaggerOptions& o) {
  dagger::DaggerConfig c;
  c.model = o.model;
  c.dataset = o.dataset;
  c.run_dir = o.out;
  c.rounds = o.rounds;
  c.episodes_per_round = o.episodes_per_round;
  c.beta = o.beta;
  c.seed = o.seed;
  c.rollouts = dagger::parse_scenario_list(o.rollouts, "--rollouts");
  c.evaluation = dagger::parse_scenario_list(o.evaluation, "--evaluation");
  c.eval_episodes = o.eval_episodes;
  c.eval_seed = o.eval_seed;
  c.feed_forward = o.feed_forward;
  c.max_samples_per_episode = o.max_samples;
  c.valid_fraction = o.valid_fraction;
  c.retrain = {.epochs = o.epochs,
               .learning_rate = o.lr,
               .lr_step_epochs = o.lr_step,
               .lr_gamma = o.lr_gamma,
               .batch_size = o.batch};
  c.max_time_s = o.max_time;
  c.episode.gripper = sim::parse_gripper(o.gripper, "--gripper");
  c.episode.latency_s = o.latency;
  c.episode.hand_in_view = o.hand_in_view;
  c.episode.mass_model = eval::parse_mass_model(o.mass, "--mass");
  c.episode.objects = sim::parse_shape_list(o.objects, "--objects");
  c.episode.perception.camera = eval::parse_camera(o.camera, "--camera");
  c.episode.perception.detector = vision::parse_detector_spec(
      !o.detector.empty() ? std::string_view(o.detector)
                          : eval::default_detector(c.episode.perception.camera),
      "--detector");
  c.threads = o.threads;
  c.resume = o.resume;
  dagger::DaggerRun run(c);
  const dagger::DaggerSummary s = run.run();
  std::printf("seegrasp dagger: %zu rounds in %s (%.0f s this session)\n",
              s.rows.empty() ? std::size_t{0} : s.rows.size() - 1, o.out.c_str(), s.wall_s);
  std::fputs(dagger::rounds_csv(c.evaluation, s.rows).c_str(), stdout);
  std::printf("rounds: %s\nfigure: %s\n", (o.out / "rounds.csv").c_str(),
              (o.out / "success_vs_round.png").c_str());
}

// What the run starts from and where it goes.
void add_input_options(CLI::App* cmd, DaggerOptions* o) {
  cmd->add_option("--model", o->model, "The starting policy (seegrasp train's model.safetensors)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--dataset", o->dataset,
                  "The dataset it was trained on (read only; each round writes RUN/round_<k>/"
                  "dataset.h5 = the previous one + the round's demonstrations)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "The run folder (created if missing)")->required();
}

// What a round rolls out, records and evaluates.
void add_round_options(CLI::App* cmd, DaggerOptions* o) {
  cmd->add_option("--rounds", o->rounds,
                  "Rounds after the starting policy; a finished run can be extended with "
                  "--resume and more rounds " + default_text(o->rounds))
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--episodes-per-round", o->episodes_per_round,
                  "Rollout episodes per round, spread evenly over --rollouts " +
                      default_text(o->episodes_per_round))
      ->check(CLI::Range(1, 1 << 24));
  cmd->add_option("--beta", o->beta,
                  "The expert acts on a tick with probability beta^k in round k (0 = the "
                  "learner alone) " + default_text(o->beta))
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--seed", o->seed,
                  "Rollout streams, mixing coins, splits and training seeds " +
                      default_text(o->seed))
      ->check(seed_number());
  cmd->add_option("--rollouts", o->rollouts,
                  "Scenarios to roll out in, comma-separated: static, side, clutter, "
                  "precision, dynamic:<m/s>, fov:<deg> (default " +
                      o->rollouts + ")");
  cmd->add_option("--evaluation", o->evaluation,
                  "Held-out scenarios evaluated on the starting policy and after every round, "
                  "same forms (default " +
                      o->evaluation + ")");
  cmd->add_option("--eval-episodes", o->eval_episodes,
                  "Held-out episodes per scenario " + default_text(o->eval_episodes))
      ->check(CLI::Range(1, 1 << 24));
  cmd->add_option("--eval-seed", o->eval_seed,
                  "Held-out evaluation seed, as seegrasp eval --seed; rollouts never use its "
                  "starts " + default_text(o->eval_seed))
      ->check(seed_number());
  add_on_off(cmd, "--feed-forward", o->feed_forward,
             "Label a moving object's states with the field plus the object's velocity (on) or "
             "the field alone (off) (default on)");
  cmd->add_option("--max-samples", o->max_samples,
                  "Recorded samples per rollout at most: a longer one keeps every k-th tick, "
                  "evenly spread (0 = all) " + default_text(o->max_samples))
      ->check(CLI::Range(0, 1 << 24));
  cmd->add_option("--valid-fraction", o->valid_fraction,
                  "Of each round's new demonstrations, the fraction put in mask/valid; the "
                  "starting split is kept " + default_text(o->valid_fraction))
      ->check(CLI::Range(0.0, 0.99));
}

// Each round's training.
void add_retrain_options(CLI::App* cmd, DaggerOptions* o) {
  cmd->add_option("--epochs", o->epochs,
                  "Training epochs per round over the whole aggregate, from the previous "
                  "round's weights " + default_text(o->epochs))
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--lr", o->lr, "Adam's initial learning rate of each round " + default_text(o->lr))
      ->check(CLI::PositiveNumber);
  cmd->add_option("--lr-step", o->lr_step,
                  "Multiply the rate by --lr-gamma every this many epochs " +
                      default_text(o->lr_step))
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--lr-gamma", o->lr_gamma, "Learning-rate factor " + default_text(o->lr_gamma))
      ->check(CLI::Range(1e-9, 1.0));
  cmd->add_option("--batch", o->batch, "Training batch " + default_text(o->batch))
      ->check(CLI::Range(1, 1 << 20));
}

// Episodes, gripper, threads and resuming.
void add_run_options(CLI::App* cmd, DaggerOptions* o) {
  cmd->add_option("--max-time", o->max_time,
                  "Simulated seconds per episode (default: seegrasp eval's, 8; dynamic 10; "
                  "precision 12)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--latency", o->latency,
                  "Seconds from a camera frame to its command at the 1 kHz stage, in rollouts "
                  "and evaluation " + default_text(o->latency))
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--gripper", o->gripper,
                  "Rollouts and evaluation with the physical Franka Hand (default: grasp, lift "
                  "and hold decide success, as in seegrasp eval) or the paper's virtual gripper "
                  "(success at convergence)");
  cmd->add_flag("--hand-in-view", o->hand_in_view,
                "The fingers in the camera's view in rollouts and evaluation (as seegrasp eval; "
                "for a model trained on such data) (default off)");
  cmd->add_option("--camera", o->camera,
                  "exact (the object's exact silhouette) or rgb (the colour camera), in rollouts "
                  "and evaluation " + default_text(o->camera));
  cmd->add_option("--detector", o->detector,
                  "exact, hsv, hsv:H1,H2,S,V or onnx:PATH (with the ONNX detector's default "
                  "settings), as seegrasp eval (default exact, hsv with --camera rgb)");
  cmd->add_option("--mass", o->mass,
                  "The objects' masses: uniform or density (as seegrasp eval) " +
                      default_text(o->mass));
  cmd->add_option("--objects", o->objects,
                  "Object shapes in rollouts and evaluation, as seegrasp eval --objects (a "
                  "learner with a yaw output turns the hand; its dataset must hold yaw labels) " +
                      default_text(o->objects));
  cmd->add_option("--threads", o->threads,
                  "Rollout, evaluation and training threads (default 0 = all cores); results do "
                  "not depend on it")
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--resume", o->resume,
                "Continue the run in --out: finished rounds are kept, an unfinished one "
                "continues where it was killed");
}

}  // namespace

void add_dagger_command(CLI::App& app) {
  auto o = std::make_shared<DaggerOptions>();
  auto* cmd = app.add_subcommand(
      "dagger",
      "On-policy data (DAgger): roll the policy out mixed with the expert, label the states it "
      "reaches with the expert, append them to the dataset, retrain, evaluate on held-out "
      "episodes; round after round (docs/dagger.md)");
  add_input_options(cmd, o.get());
  add_round_options(cmd, o.get());
  add_retrain_options(cmd, o.get());
  add_run_options(cmd, o.get());
  auto retired = std::make_shared<RetiredOptions>(cmd);
  retired->add("--no-feed-forward", "use --feed-forward off");
  cmd->callback([o, retired] {
    retired->refuse_given();
    run_dagger(*o);
  });
}

}  // namespace seegrasp::cli
