// The demo's markdown report from plain aggregates: the table's cells, the targets' verdicts, no
// tracker references.
#include "seegrasp/report/demo_report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <unistd.h>

#include <fstream>
#include <regex>

namespace seegrasp::report {
namespace {

namespace fs = std::filesystem;

eval::Aggregate aggregate(int successes, int episodes, double error_mm) {
  eval::Aggregate a;
  a.episodes = episodes;
  a.successes = successes;
  a.success_rate = double(successes) / episodes;
  a.final_error_mm_median = error_mm;
  a.time_to_converge_s_median = 1.234;
  a.gamma_mean = 0.0125;
  a.ew_mean = -0.25;
  a.at_target = successes;
  a.not_at_target = episodes - successes;
  a.gamma_at_target_median = 0.0125;  // m/s: 12.50 mm/s in the table
  a.ew_abs_at_target_median = 0.25;
  a.synergy_rank_correlation_mean = -0.5;
  a.outcomes = {{"timeout", 2}, {"lifted", successes}};
  a.physical = true;
  a.lift_success_rate = a.success_rate;
  a.knocked_rate = 0.025;
  a.time_to_lift_s_median = 3.2;
  a.time_to_lift_s_p10 = 2.9;
  a.time_to_lift_s_p90 = 3.5;
  a.displacement_before_grasp_mm_median = 0.42;
  a.grasp_force_n_median = 20.0;
  a.contact_force_before_grasp_n_p90 = 14.4;
  a.contact_force_before_grasp_n_max = 161.6;
  return a;
}

DemoReport example() {
  DemoReport r;
  r.command = "seegrasp demo --out somewhere";
  r.episodes = 40;
  r.seed = 1000;
  r.steps = {{"generate dataset.h5", 12.34}, {"train model.safetensors", -1}};
  r.evaluations.push_back({"policy_static", "policy, static", aggregate(38, 40, 2.5)});
  eval::Aggregate precision = aggregate(40, 40, 1.0);
  // One episode that ended in the table would make the mean; the median at the target is read.
  precision.gamma_mean = 0.4;
  precision.gamma_at_target_median = 0.003;  // misses <= 2 mm/s
  precision.ew_abs_at_target_median = 0.001;
  r.evaluations.push_back({"policy_precision", "policy, precision protocol", precision});
  return r;
}

TEST(DemoReport, WritesTheTableFromTheAggregates) {
  const std::string md = demo_report_markdown(example(), fs::temp_directory_path());
  EXPECT_NE(md.find("`seegrasp demo --out somewhere`"), std::string::npos);
  EXPECT_NE(md.find("| generate dataset.h5 | 12.3 s |"), std::string::npos);
  EXPECT_NE(md.find("| train model.safetensors | reused (--reuse) |"), std::string::npos);
  EXPECT_NE(md.find("## Results (40 episodes each, held-out seed 1000)"), std::string::npos);
  // Not measured (NaN) cells are "-"; outcomes in name order.
  EXPECT_NE(md.find("| policy, static | 95% (38/40) | 2% | 3.20 (2.90-3.50) | 0.42 | 20.0 | 14 / 162 | "
                    "2.50 | 1.23 | 38/40 | 12.50 | 0.2500 | -0.50 | - | lifted 38, timeout 2 |"),
            std::string::npos)
      << md;
}

TEST(DemoReport, JudgesEachTargetOrSaysItWasNotRun) {
  const std::string md = demo_report_markdown(example(), fs::temp_directory_path());
  EXPECT_NE(md.find("| static, sphere: lifted | >= 95% | 95.0% | met |"), std::string::npos) << md;
  EXPECT_NE(md.find("| static: knocked before the grasp | <= 2% | 2.5% | **missed** |"),
            std::string::npos);
  EXPECT_NE(md.find("| apple-like body: lifted | >= 95% | - | not run |"), std::string::npos);
  EXPECT_NE(md.find("| final position error, median | <= 3 mm | 2.50 mm | met |"),
            std::string::npos);
  EXPECT_NE(md.find("| precision: gamma median at the target | <= 2 mm/s | 3.00 mm/s | "
                    "**missed** |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| precision: \\|e_w\\| median at the target | <= 0.005 | 0.0010 | met |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| dynamic 3 cm/s: lifted | >= 90% | - | not run |"), std::string::npos);
  DemoReport stricter = example();
  stricter.targets.final_error_mm = 2.0;
  EXPECT_NE(demo_report_markdown(stricter, fs::temp_directory_path())
                .find("| final position error, median | <= 2 mm | 2.50 mm | **missed** |"),
            std::string::npos);
}

TEST(DemoReport, AFigureNoEpisodeReachedIsAMissNotARunLeftOut) {
  DemoReport r = example();
  for (EvaluationRow& row : r.evaluations) {
    if (row.name == "policy_precision") row.aggregate.gamma_at_target_median = NAN;
  }
  const std::string md = demo_report_markdown(r, fs::temp_directory_path());
  EXPECT_NE(md.find("| precision: gamma median at the target | <= 2 mm/s | - | **missed** (no "
                    "episode reached it) |"),
            std::string::npos)
      << md;
}

TEST(DemoReport, NamesItsOwnGoalsNotATrackersNumbers) {
  const std::string md = demo_report_markdown(example(), fs::temp_directory_path());
  EXPECT_FALSE(std::regex_search(md, std::regex("[Ii]ssue|#[0-9]"))) << md;
}

TEST(DemoReport, LinksOnlyTheFiguresThatExist) {
  const fs::path dir =
      fs::temp_directory_path() / ("seegrasp_demo_report_" + std::to_string(::getpid()));
  fs::create_directories(dir / "figures");
  std::string md = demo_report_markdown(example(), dir);
  EXPECT_EQ(md.find("figures/synergy.png"), std::string::npos);
  EXPECT_EQ(md.find("[episode.mp4]"), std::string::npos);
  { std::ofstream(dir / "figures" / "synergy.png") << "x"; }
  md = demo_report_markdown(example(), dir);
  EXPECT_NE(md.find("](figures/synergy.png)"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace seegrasp::report
