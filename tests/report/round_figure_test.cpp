// The round curve: one line per scenario, its CSV beside the PNG, lengths checked.
#include "seegrasp/report/round_figure.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::report {
namespace {

namespace fs = std::filesystem;

TEST(RoundFigure, WritesTheCurveAndItsSeries) {
  const fs::path dir =
      fs::temp_directory_path() / ("seegrasp-round-figure-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto files = write_round_figure(
      {0, 1, 2}, {{"static", {1.0, 1.0, 0.99}}, {"dynamic:50", {0.53, 0.8, 0.925}}},
      dir / "success_vs_round.png");
  ASSERT_EQ(files.size(), 2u);
  const cv::Mat png = cv::imread(files[0].string());
  EXPECT_FALSE(png.empty());
  EXPECT_EQ(read_file(files[1], 1 << 20),
            "round,success_rate_static,success_rate_dynamic:50\n"
            "0,1,0.53\n1,1,0.8\n2,0.99,0.925\n");
  EXPECT_THROW(write_round_figure({0, 1}, {{"static", {1.0}}}, dir / "bad.png"), ConfigError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace seegrasp::report
