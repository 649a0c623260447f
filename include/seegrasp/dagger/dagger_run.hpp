#pragma once
// The DAgger loop behind `seegrasp dagger` (docs/dagger.md): round after round, roll the current
// policy out mixed with the expert, label what it saw, append it to the dataset, retrain, and
// evaluate on a held-out set, so that RUN/rounds.csv shows whether each round helped.
//
// The run folder (config.run_dir):
//   config.json                 the result fields and the starting files' fingerprints
//   rounds.csv                  one row per finished round (row 0: the starting policy)
//   success_vs_round.png/.csv   success rate against round, one line per held-out scenario
//   round_0/eval/<s>.json       the starting policy's held-out evaluation (eval's JSON)
//   round_<k>/rollouts.json     what round k's rollouts did (per scenario: episodes, successes
//                               of the mixed policy, demos, pairs, the expert's share)
//   round_<k>/dataset.h5        the aggregate: the previous round's dataset + round k's demos
//   round_<k>/train/            the trainer's run folder (from round k-1's model.safetensors)
//   round_<k>/trained.json      the training summary (written when training finished)
//   round_<k>/eval/<s>.json     round k's held-out evaluation, one file per scenario
//   round_<k>/round.json        round k's row (written last: the round is done)
// Every file is written atomically.
//
// Resume (config.resume): a finished round (round.json) is not redone; an unfinished one
// continues from what it committed: rollouts and the aggregate are redone unless dataset.h5 is
// there (they are deterministic), training resumes from its checkpoint (bit-identical, as
// `seegrasp train --resume`), each evaluation file that exists is kept. A folder started with
// other result fields, another starting model or dataset is refused, listing the differences;
// `rounds` may grow (a finished run extended by more rounds).
//
// Determinism: for a config the files have the same bytes whatever the thread count and
// whatever interruptions (wall times, which rounds.csv also reports, excepted).
//
// Threading: run() from one thread; it runs the rollout, trainer and evaluation threads itself.
#include <array>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "seegrasp/dagger/dagger_config.hpp"

namespace seegrasp::dagger {

// One row of rounds.csv.
struct RoundRow {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  int round = 0;
  double beta = 1.0;              // the expert's share of the round's ticks (row 0: its data)
  int episodes = 0;               // rollouts (row 0: 0)
  int demos_added = 0;            // row 0: the starting dataset's demonstrations
  std::uint64_t pairs_added = 0;  // row 0: its pairs
  std::uint64_t pairs_total = 0;  // in the round's dataset
  double expert_share = kNaN;     // recorded ticks on which the expert acted
  // The previous policy's MSE (normalised units, mean of the 4 outputs) on the states it reached
  // this round, before training on them: DAgger's quantity.
  double learner_loss = kNaN;
  // After training: the validation loss of the model kept (the lowest, on the round's
  // mask/valid, which includes a share of every round), and on the starting dataset's mask/valid
  // alone (comparable across rounds). Row 0: the starting policy on the starting split, both.
  double valid_loss = kNaN;
  double valid_loss_initial_split = kNaN;
  std::vector<double> success;         // per held-out scenario (config.evaluation order), [0, 1]
  std::vector<double> final_error_mm;  // median per scenario, mm
  double rollout_s = 0.0, train_s = 0.0, eval_s = 0.0;  // wall time of the session that did it
};

// Phases of a round, for DaggerHooks::after_phase.
enum class Phase { Rollouts, Training, Evaluation, Round };

struct DaggerHooks {
  std::FILE* progress = stderr;  // progress lines (nullptr: none)
  // Notes for the user ("round 2: resuming training"). Empty: a line on `progress`.
  std::function<void(const std::string&)> message{};
  // For tests: called after a phase of a round has committed its files; an exception thrown
  // from it leaves the folder as a kill at that moment would.
  std::function<void(int round, Phase phase)> after_phase{};
  // For tests: stop a round's training after this many steps as a kill would (0: never).
  std::int64_t stop_training_after_steps = 0;
};

struct DaggerSummary {
  std::vector<RoundRow> rows;  // row 0 and every finished round
  bool stopped = false;        // stop_training_after_steps hit
  double wall_s = 0.0;
};

class DaggerRun {
 public:
  // Validates the config and inspects the run folder (the resume checks), writes nothing yet.
  // Throws ConfigError (bad config, a folder holding a run without resume, or another run's),
  // FileError/FormatError for unreadable starting files.
  explicit DaggerRun(DaggerConfig config, DaggerHooks hooks = {});
  ~DaggerRun();
  DaggerRun(const DaggerRun&) = delete;
  DaggerRun& operator=(const DaggerRun&) = delete;

  // Runs (or resumes) rounds 0..config.rounds. Throws what the phases throw (Error, FileError,
  // FormatError, train::DivergedError); everything committed before stays.
  DaggerSummary run();

  const DaggerConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// rounds.csv's header for these held-out scenarios, and a row as text.
std::vector<std::string> rounds_csv_header(const std::vector<ScenarioSpec>& evaluation);
std::string rounds_csv(const std::vector<ScenarioSpec>& evaluation,
                       const std::vector<RoundRow>& rows);

}  // namespace seegrasp::dagger
