// Figures and the episode video drawn from short closed-loop evaluations.
#include "seegrasp/report/figures.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include <fstream>
#include <sstream>

#include "seegrasp/core/error.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/report/camera_frames.hpp"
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

TEST(ReportFigures, SuccessAgainstNoiseHasOneSeriesPerControllerAndItsCsv) {
  std::vector<Evaluation> policy(2), ibvs(2);
  for (int i = 0; i < 2; ++i) {
    policy[i].config.perception.noise_scale = ibvs[i].config.perception.noise_scale = 0.5 * i;
    policy[i].aggregate.success_rate = 1.0 - 0.1 * i;
    ibvs[i].aggregate.success_rate = 1.0 - 0.4 * i;
    policy[i].aggregate.episodes = ibvs[i].aggregate.episodes = 10;
  }
  const fs::path png = scratch() / "noise" / "success_vs_noise_scale.png";
  const auto files = write_sweep_figure({{"policy", {&policy[0], &policy[1]}},
                                         {"ibvs", {&ibvs[0], &ibvs[1]}}},
                                        "noise_scale", png);
  ASSERT_EQ(files.size(), 3u);
  EXPECT_FALSE(cv::imread(files[0].string()).empty());
  std::ifstream csv(files[1]);
  std::stringstream text;
  text << csv.rdbuf();
  EXPECT_EQ(text.str().substr(0, text.str().find('\n')), "run,noise_scale,success_rate,episodes");
  EXPECT_NE(text.str().find("1,0.5,0.6"), std::string::npos) << text.str();
  std::ifstream runs(files[2]);
  std::stringstream labels;
  labels << runs.rdbuf();
  EXPECT_EQ(labels.str(), "run,label\n0,policy\n1,ibvs\n");
  fs::remove_all(png.parent_path());
}

TEST(ReportCameraFrames, WritesTheColourFramesBesideTheControllersInput) {
  EvalConfig c = small(ControllerKind::Ibvs, 1);
  c.max_time_s = 0.6;  // 15 ticks: frames 0, 5, 10
  EXPECT_THROW(write_camera_frames(c, 0, scratch() / "none"), ConfigError);  // exact camera
  c.perception.camera = eval::CameraKind::Rgb;
  c.perception.detector = vision::parse_detector_spec("hsv", "t");
  const fs::path dir = scratch() / "frames";
  EXPECT_EQ(write_camera_frames(c, 0, dir), 3u);
  for (const char* name : {"frame_0000.png", "frame_0005.png", "frame_0010.png"}) {
    const cv::Mat img = cv::imread((dir / name).string());
    ASSERT_FALSE(img.empty()) << name;
    EXPECT_EQ(img.cols, 2 * img.rows) << "the frame beside the controller's input";
    EXPECT_EQ(img.rows, 4 * 64);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace seegrasp::report
