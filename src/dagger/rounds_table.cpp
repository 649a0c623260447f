#include "rounds_table.hpp"

#include <cmath>
#include <sstream>

#include "seegrasp/core/error.hpp"
#include "seegrasp/report/round_figure.hpp"

namespace seegrasp::dagger {

namespace fs = std::filesystem;

namespace detail {

std::string file_name(const ScenarioSpec& s) {
  std::string name = s.name();
  for (char& c : name) {
    if (c == ':') c = '_';
    if (c == '.') c = 'p';
  }
  return name;
}

Json row_json(const RoundRow& r, const std::vector<ScenarioSpec>& evaluation) {
  Json j;
  j["round"] = r.round;
  j["beta"] = r.beta;
  j["episodes"] = r.episodes;
  j["demos_added"] = r.demos_added;
  j["pairs_added"] = r.pairs_added;
  j["pairs_total"] = r.pairs_total;
  j["expert_share"] = number(r.expert_share);
  j["learner_loss"] = number(r.learner_loss);
  j["valid_loss"] = number(r.valid_loss);
  j["valid_loss_initial_split"] = number(r.valid_loss_initial_split);
  Json success = Json::object(), error = Json::object();
  for (std::size_t i = 0; i < evaluation.size(); ++i) {
    success[evaluation[i].name()] = number(r.success[i]);
    error[evaluation[i].name()] = number(r.final_error_mm[i]);
  }
  j["success"] = success;
  j["final_error_mm_median"] = error;
  j["rollout_s"] = r.rollout_s;
  j["train_s"] = r.train_s;
  j["eval_s"] = r.eval_s;
  return j;
}

RoundRow row_from_json(const Json& j, const std::vector<ScenarioSpec>& evaluation,
                       const fs::path& path) {
  try {
    RoundRow r;
    r.round = j.at("round").get<int>();
    r.beta = j.at("beta").get<double>();
    r.episodes = j.at("episodes").get<int>();
    r.demos_added = j.at("demos_added").get<int>();
    r.pairs_added = j.at("pairs_added").get<std::uint64_t>();
    r.pairs_total = j.at("pairs_total").get<std::uint64_t>();
    r.expert_share = number_of(j.at("expert_share"));
    r.learner_loss = number_of(j.at("learner_loss"));
    r.valid_loss = number_of(j.at("valid_loss"));
    r.valid_loss_initial_split = number_of(j.at("valid_loss_initial_split"));
    for (const ScenarioSpec& s : evaluation) {
      r.success.push_back(number_of(j.at("success").at(s.name())));
      r.final_error_mm.push_back(number_of(j.at("final_error_mm_median").at(s.name())));
    }
    r.rollout_s = j.at("rollout_s").get<double>();
    r.train_s = j.at("train_s").get<double>();
    r.eval_s = j.at("eval_s").get<double>();
    return r;
  } catch (const Json::exception& e) {
    throw FormatError(path.string() + ": not a round record of this run (" + e.what() + ")");
  }
}

void write_figure(const fs::path& png, const std::vector<ScenarioSpec>& evaluation,
                  const std::vector<RoundRow>& rows) {
  std::vector<int> rounds;
  for (const RoundRow& r : rows) rounds.push_back(r.round);
  std::vector<report::RoundSeries> series;
  for (std::size_t i = 0; i < evaluation.size(); ++i) {
    report::RoundSeries s{.label = evaluation[i].name(), .success = {}};
    for (const RoundRow& r : rows) s.success.push_back(r.success.at(i));
    series.push_back(std::move(s));
  }
  report::write_round_figure(rounds, series, png);
}

}  // namespace detail

namespace {

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  std::ostringstream out;
  out.precision(9);
  out << v;
  return out.str();
}

}  // namespace

std::vector<std::string> rounds_csv_header(const std::vector<ScenarioSpec>& evaluation) {
  std::vector<std::string> h = {
      "round",       "beta",         "episodes",     "demos_added", "pairs_added",
      "pairs_total", "expert_share", "learner_loss", "valid_loss",  "valid_loss_initial_split"};
  for (const ScenarioSpec& s : evaluation) h.push_back("success_" + detail::file_name(s));
  for (const ScenarioSpec& s : evaluation) h.push_back("final_error_mm_" + detail::file_name(s));
  for (const char* t : {"rollout_s", "train_s", "eval_s"}) h.push_back(t);
  return h;
}

std::string rounds_csv(const std::vector<ScenarioSpec>& evaluation,
                       const std::vector<RoundRow>& rows) {
  std::string out;
  const std::vector<std::string> header = rounds_csv_header(evaluation);
  for (std::size_t i = 0; i < header.size(); ++i) out += (i ? "," : "") + header[i];
  out += "\n";
  for (const RoundRow& r : rows) {
    std::vector<std::string> f = {
        std::to_string(r.round),       csv_number(r.beta),
        std::to_string(r.episodes),    std::to_string(r.demos_added),
        std::to_string(r.pairs_added), std::to_string(r.pairs_total),
        csv_number(r.expert_share),    csv_number(r.learner_loss),
        csv_number(r.valid_loss),      csv_number(r.valid_loss_initial_split)};
    for (double v : r.success) f.push_back(csv_number(v));
    for (double v : r.final_error_mm) f.push_back(csv_number(v));
    for (double v : {r.rollout_s, r.train_s, r.eval_s}) {
      std::ostringstream t;
      t.setf(std::ios::fixed);
      t.precision(1);
      t << v;
      f.push_back(t.str());
    }
    for (std::size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    out += "\n";
  }
  return out;
}

}  // namespace seegrasp::dagger
