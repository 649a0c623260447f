// Figures and the episode video drawn from short closed-loop evaluations.
#include "seegrasp/report/figures.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/report/episode_video.hpp"

namespace seegrasp::report {
namespace {

namespace fs = std::filesystem;
using eval::ControllerKind;
using eval::EpisodeResult;
using eval::EvalConfig;
using eval::EvaluateOptions;
using eval::Evaluation;

fs::path scratch() {
  const fs::path dir =
      fs::temp_directory_path() / ("seegrasp_report_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

EvalConfig small(ControllerKind kind, int episodes) {
  EvalConfig c;
  c.controller = kind;
  c.episodes = episodes;
  c.seed = 7;
  c.threads = 1;
  c.image_size = 64;  // fast renders; the geometry does not depend on it
  c.max_time_s = 6.0;
  return c;
}

TEST(ReportFigures, WritesReadablePngsAndCsvs) {
  EvalConfig c = small(ControllerKind::Expert, 2);
  c.max_time_s = 4.0;
  EvaluateOptions options;
  options.keep_traces = true;
  const Evaluation e = evaluate(c, options);
  const fs::path dir = scratch() / "figures";
  std::vector<fs::path> files = write_episode_figures(e, dir);
  const auto synergy = write_synergy_figure({{"expert", &e}}, dir / "synergy.png");
  files.insert(files.end(), synergy.begin(), synergy.end());
  ASSERT_GE(files.size(), 6u);
  for (const fs::path& f : files) {
    ASSERT_TRUE(fs::exists(f)) << f;
    EXPECT_GT(fs::file_size(f), 10u) << f;
    if (f.extension() == ".png") {
      const cv::Mat img = cv::imread(f.string());
      EXPECT_FALSE(img.empty()) << f;
    }
  }
  fs::remove_all(dir);
}

TEST(ReportVideo, WritesAnMp4OfOneEpisode) {
  EvalConfig c = small(ControllerKind::Expert, 1);
  c.max_time_s = 0.6;  // 15 frames
  const fs::path path = scratch() / "episode.mp4";
  const EpisodeResult r = write_episode_video(c, 0, path);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_GT(fs::file_size(path), 1000u);
  EXPECT_EQ(r.ticks.size(), 15u);
  for (const auto& entry : fs::directory_iterator(path.parent_path())) {
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << "temporary left behind";
  }
  fs::remove(path);
}

}  // namespace
}  // namespace seegrasp::report
