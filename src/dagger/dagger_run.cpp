// The round loop: round 0 evaluates the starting policy; each later round rolls out, trains and
// evaluates, committing each phase's files before the next, and a finished round (round.json) is
// read back rather than redone.
#include "seegrasp/dagger/dagger_run.hpp"

#include <chrono>

#include "dagger_run_impl.hpp"
#include "rounds_table.hpp"
#include "seegrasp/core/atomic_file.hpp"

namespace seegrasp::dagger {

namespace fs = std::filesystem;
using detail::Json;
using detail::number_of;

DaggerSummary DaggerRun::Impl::run() {
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(config.run_dir);
  const fs::path config_path = config.run_dir / "config.json";
  if (!fs::exists(config_path)) detail::write_json(config_path, identity());

  DaggerSummary summary;
  std::vector<RoundRow>& rows = summary.rows;
  for (int k = 0; k <= config.rounds; ++k) {
    const fs::path done = round_dir(k) / "round.json";
    if (fs::exists(done)) {
      rows.push_back(detail::row_from_json(detail::read_json(done), config.evaluation, done));
      continue;
    }
    // The rows so far are the files' (a resumed run rewrites rounds.csv from them).
    if (k == 0) {
      RoundRow row = round_zero();
      after(0, Phase::Evaluation);
      write_round(row, rows);
      after(0, Phase::Round);
      continue;
    }
    const std::optional<RoundRow> row = round(k);
    if (!row) {
      summary.stopped = true;
      break;
    }
    write_round(*row, rows);
    after(k, Phase::Round);
  }
  if (!rows.empty() && !summary.stopped) {
    // The files reflect exactly the rows of this config (a shorter --rounds included).
    write_file_atomically(config.run_dir / "rounds.csv", rounds_csv(config.evaluation, rows));
    detail::write_figure(config.run_dir / "success_vs_round.png", config.evaluation, rows);
  }
  summary.wall_s = detail::seconds_since(t0);
  return summary;
}

std::optional<RoundRow> DaggerRun::Impl::round(int k) {
  RoundRow row;
  row.round = k;
  const Json r = rollouts(k);
  after(k, Phase::Rollouts);
  row.beta = r.at("beta").get<double>();
  row.episodes = r.at("episodes").get<int>();
  row.demos_added = r.at("demos").get<int>();
  row.pairs_added = r.at("pairs").get<std::uint64_t>();
  row.expert_share = row.pairs_added > 0
                         ? r.at("expert_ticks").get<double>() / double(row.pairs_added)
                         : RoundRow::kNaN;
  row.learner_loss = number_of(r.at("learner_loss"));
  row.rollout_s = r.at("rollout_s").get<double>();

  const std::optional<Json> trained = retrain(k);
  if (!trained) return std::nullopt;
  after(k, Phase::Training);
  row.valid_loss = number_of(trained->at("best_valid_loss"));
  row.train_s = trained->at("train_s").get<double>();

  const fs::path model_path = round_dir(k) / "train" / "model.safetensors";
  {
    const dataset::Reader reader(dataset_of(k));
    row.pairs_total = reader.total_samples();
    const nn::Model model = nn::load_model(model_path);
    row.valid_loss_initial_split = detail::validation_loss(model, reader, initial_valid);
  }
  evaluate_round(k, model_path, row);
  after(k, Phase::Evaluation);
  return row;
}

void DaggerRun::Impl::write_round(const RoundRow& row, std::vector<RoundRow>& rows) {
  detail::write_json(round_dir(row.round) / "round.json", detail::row_json(row, config.evaluation));
  rows.push_back(row);
  write_file_atomically(config.run_dir / "rounds.csv", rounds_csv(config.evaluation, rows));
  detail::write_figure(config.run_dir / "success_vs_round.png", config.evaluation, rows);
}

DaggerRun::DaggerRun(DaggerConfig config, DaggerHooks hooks)
    : impl_(std::make_unique<Impl>(std::move(config), std::move(hooks))) {}
DaggerRun::~DaggerRun() = default;
DaggerSummary DaggerRun::run() { return impl_->run(); }
const DaggerConfig& DaggerRun::config() const { return impl_->config; }

}  // namespace seegrasp::dagger
