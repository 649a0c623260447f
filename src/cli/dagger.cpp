// `seegrasp dagger`: on-policy data (DAgger) for a trained policy (include/seegrasp/dagger/,
// docs/dagger.md): rounds of rollouts labelled by the expert, appended to the dataset, retraining
// and a held-out evaluation; RUN/rounds.csv and RUN/success_vs_round.png.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "command.hpp"
#include "whole_number.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dagger/dagger_run.hpp"

namespace seegrasp::cli {
namespace {

namespace fs = std::filesystem;

struct DaggerOptions {
  fs::path model, dataset, out;
  int rounds = 3;
  int episodes_per_round = 150;
  double beta = 0.5;
  std::uint64_t seed = 0;
  std::string rollouts = dagger::scenario_list_name(dagger::DaggerConfig::default_rollouts());
  std::string evaluation = dagger::scenario_list_name(dagger::DaggerConfig::default_evaluation());
  int eval_episodes = 100;
  std::uint64_t eval_seed = 1;
  bool no_feed_forward = false;
  int max_samples = 0;
  double valid_fraction = 0.1;
  int epochs = 2;
  double lr = 5e-4;
  int lr_step = 1;
  double lr_gamma = 0.5;
  int batch = 64;
  double max_time = 0.0;
  std::string gripper = "physical";
  int threads = 0;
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
  c.feed_forward = !o.no_feed_forward;
  c.max_samples_per_episode = o.max_samples;
  c.valid_fraction = o.valid_fraction;
  c.retrain = {.epochs = o.epochs,
               .learning_rate = o.lr,
               .lr_step_epochs = o.lr_step,
               .lr_gamma = o.lr_gamma,
               .batch_size = o.batch};
  c.max_time_s = o.max_time;
  c.episode.gripper = sim::parse_gripper(o.gripper, "--gripper");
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

}  // namespace

void add_dagger_command(CLI::App& app) {
  auto o = std::make_shared<DaggerOptions>();
  auto* cmd = app.add_subcommand(
      "dagger",
      "On-policy data (DAgger): roll the policy out mixed with the expert, label the states it "
      "reaches with the expert, append them to the dataset, retrain, evaluate on held-out "
      "episodes; round after round (docs/dagger.md)");
  cmd->add_option("--model", o->model, "The starting policy (seegrasp train's model.safetensors)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--dataset", o->dataset,
                  "The dataset it was trained on (read only; each round writes RUN/round_<k>/"
                  "dataset.h5 = the previous one + the round's demonstrations)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "The run folder (created if missing)")->required();
  cmd->add_option("--rounds", o->rounds,
                  "Rounds after the starting policy (default 3); a finished run can be "
                  "extended with --resume and more rounds")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--episodes-per-round", o->episodes_per_round,
                  "Rollout episodes per round, spread evenly over --rollouts (default 150)")
      ->check(CLI::Range(1, 1 << 24));
  cmd->add_option("--beta", o->beta,
                  "The expert acts on a tick with probability beta^k in round k (default 0.5; "
                  "0 = the learner alone)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--seed", o->seed,
                  "Rollout streams, mixing coins, splits and training seeds (default 0)")
      ->check(seed_number());
  cmd->add_option("--rollouts", o->rollouts,
                  "Scenarios to roll out in, comma-separated: static, side, precision, "
                  "dynamic:<mm/s>, fov:<deg> (default " +
                      o->rollouts + ")");
  cmd->add_option("--evaluation", o->evaluation,
                  "Held-out scenarios evaluated on the starting policy and after every round, "
                  "same forms (default " +
                      o->evaluation + ")");
  cmd->add_option("--eval-episodes", o->eval_episodes,
                  "Held-out episodes per scenario (default 100)")
      ->check(CLI::Range(1, 1 << 24));
  cmd->add_option("--eval-seed", o->eval_seed,
                  "Held-out evaluation seed, as seegrasp eval --seed (default 1); rollouts "
                  "never use its starts")
      ->check(seed_number());
  cmd->add_flag("--no-feed-forward", o->no_feed_forward,
                "Label a moving object's states with the field alone (default: the field plus "
                "the object's velocity)");
  cmd->add_option("--max-samples", o->max_samples,
                  "Recorded samples per rollout at most: a longer one keeps every k-th tick, "
                  "evenly spread (default 0 = all)")
      ->check(CLI::Range(0, 1 << 24));
  cmd->add_option("--valid-fraction", o->valid_fraction,
                  "Of each round's new demonstrations, the fraction put in mask/valid (default "
                  "0.1); the starting split is kept")
      ->check(CLI::Range(0.0, 0.99));
  cmd->add_option("--epochs", o->epochs,
                  "Training epochs per round over the whole aggregate, from the previous "
                  "round's weights (default 2)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--lr", o->lr, "Adam's initial learning rate of each round (default 5e-4)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--lr-step", o->lr_step,
                  "Multiply the rate by --lr-gamma every this many epochs (default 1)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--lr-gamma", o->lr_gamma, "Learning-rate factor (default 0.5)")
      ->check(CLI::Range(1e-9, 1.0));
  cmd->add_option("--batch", o->batch, "Training batch (default 64)")
      ->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--max-time", o->max_time,
                  "Simulated seconds per episode (default: seegrasp eval's, 8; dynamic 10; "
                  "precision 12)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--gripper", o->gripper,
                  "Rollouts and evaluation with the physical Franka Hand (default: grasp, lift "
                  "and hold decide success, as in seegrasp eval) or the paper's virtual gripper "
                  "(success at convergence)");
  cmd->add_option("--threads", o->threads,
                  "Rollout, evaluation and training threads (default 0 = all cores); results do "
                  "not depend on it")
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--resume", o->resume,
                "Continue the run in --out: finished rounds are kept, an unfinished one "
                "continues where it was killed");
  cmd->callback([o] { run_dagger(*o); });
}

}  // namespace seegrasp::cli
