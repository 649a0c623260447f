// An evaluation's JSON read back: the aggregate survives the round trip exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "seegrasp/core/error.hpp"
#include "seegrasp/eval/evaluation.hpp"

namespace seegrasp::eval {
namespace {

EpisodeResult episode(std::uint64_t index, bool success, double error, double gamma) {
  EpisodeResult e;
  e.index = index;
  e.success = success;
  e.outcome = success ? Outcome::Grasped : Outcome::Timeout;
  e.final_error = error;
  e.gamma = gamma;
  e.ew = success ? 0.01 : kNaN;
  e.time_to_converge_s = 1.0 + 0.1 * double(index);
  e.time_to_grasp_s = success ? 1.5 : kNaN;
  e.path_length = 0.3;
  return e;
}

void expect_same(double a, double b, const char* what) {
  if (std::isnan(a)) {
    EXPECT_TRUE(std::isnan(b)) << what;
  } else {
    EXPECT_EQ(a, b) << what;
  }
}

TEST(EvaluationJson, TheAggregateReadsBackExactly) {
  Evaluation e;
  e.config.episodes = 3;
  e.episodes = {episode(0, true, 0.0021, 0.004), episode(1, false, 0.0123, 0.001),
                episode(2, true, 1.0 / 3.0, 0.1 / 7.0)};
  e.aggregate = aggregate(e.episodes);
  const Aggregate a = e.aggregate;
  const Aggregate b = aggregate_from_json(to_json(e), "test.json");
  EXPECT_EQ(b.episodes, 3);
  EXPECT_EQ(b.successes, a.successes);
  expect_same(a.success_rate, b.success_rate, "success_rate");
  expect_same(a.gamma_mean, b.gamma_mean, "gamma_mean");
  expect_same(a.ew_abs_mean, b.ew_abs_mean, "ew_abs_mean");
  expect_same(a.final_error_mm_median, b.final_error_mm_median, "final_error_mm_median");
  expect_same(a.time_to_converge_s_median, b.time_to_converge_s_median, "converge");
  expect_same(a.synergy_max_far, b.synergy_max_far, "synergy_max_far");  // NaN: no synergy
  EXPECT_EQ(b.outcomes, a.outcomes);
  EXPECT_EQ(b.at_target, a.at_target);
  expect_same(a.gamma_at_target_median, b.gamma_at_target_median, "gamma_at_target_median");
  expect_same(a.ew_abs_at_target_p90, b.ew_abs_at_target_p90, "ew_abs_at_target_p90");
}

// The paper's gamma and e_w at the target: 39 episodes at standstill with a small gamma and one
// that ended with the fingers in the table (no standstill, gamma 0.4 m/s). The mean over all is
// the outlier's; the at-target figures are the 39's, and the one is counted beside them.
TEST(EvaluationJson, GammaAndEwAreReadOverTheEpisodesThatReachedTheTarget) {
  std::vector<EpisodeResult> episodes;
  for (int i = 0; i < 40; ++i) {
    EpisodeResult e = episode(static_cast<std::uint64_t>(i), i != 7, 0.001, 0.0003 + 1e-5 * i);
    e.time_to_converge_s = kNaN;  // the precision protocol never latches
    e.standstill = i != 7;
    e.ew = i != 7 ? 0.0005 : 0.95;
    if (i == 7) e.gamma = 0.403;
    episodes.push_back(e);
  }
  const Aggregate a = aggregate(episodes);
  EXPECT_EQ(a.at_target, 39);
  EXPECT_EQ(a.not_at_target, 1);
  EXPECT_GT(a.gamma_mean, 0.01);                // the one outlier's mean
  EXPECT_LT(a.gamma_at_target_median, 0.0006);  // the 39's: about 0.5 mm/s
  EXPECT_LT(a.gamma_at_target_p90, 0.0007);
  EXPECT_DOUBLE_EQ(a.ew_abs_at_target_median, 0.0005);
  EXPECT_TRUE(reached_target(episodes[0]));
  EXPECT_FALSE(reached_target(episodes[7]));
}

TEST(EvaluationJson, RefusesWhatIsNotAnEvaluation) {
  EXPECT_THROW(aggregate_from_json("{\"format\": \"seegrasp-dataset\"}", "x.json"), FormatError);
  EXPECT_THROW(aggregate_from_json("not json", "x.json"), FormatError);
  EXPECT_THROW(
      aggregate_from_json(
          R"({"format": "seegrasp-eval", "episodes": 1, "successes": 1, "gamma_mean": "a"})",
          "x.json"),
      FormatError);
}

}  // namespace
}  // namespace seegrasp::eval
