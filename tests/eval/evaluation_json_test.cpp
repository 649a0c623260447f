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
