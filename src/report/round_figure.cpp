#include "seegrasp/report/round_figure.hpp"

#include <algorithm>

#include "seegrasp/core/error.hpp"
#include "seegrasp/report/plot.hpp"
#include "seegrasp/vision/image_io.hpp"

namespace seegrasp::report {

std::vector<std::filesystem::path> write_round_figure(const std::vector<int>& rounds,
                                                      const std::vector<RoundSeries>& series,
                                                      const std::filesystem::path& png) {
  Plot plot("Held-out success after each round", "round (0 = the starting policy)",
            "success rate (%)");
  std::vector<double> x(rounds.begin(), rounds.end());
  std::vector<std::string> header = {"round"};
  std::vector<std::vector<double>> rows;
  for (int r : rounds) rows.push_back({double(r)});
  for (std::size_t i = 0; i < series.size(); ++i) {
    const RoundSeries& s = series[i];
    if (s.success.size() != rounds.size()) {
      throw ConfigError("write_round_figure: series \"" + s.label + "\" has " +
                        std::to_string(s.success.size()) + " values, expected one per round (" +
                        std::to_string(rounds.size()) + ")");
    }
    std::vector<double> y;
    for (std::size_t k = 0; k < rounds.size(); ++k) {
      y.push_back(100.0 * s.success[k]);
      rows[k].push_back(s.success[k]);
    }
    const cv::Scalar c = palette(static_cast<int>(i));
    plot.add({.label = s.label, .x = x, .y = y, .colour = c, .thickness = 2});
    plot.add(
        {.label = "", .x = x, .y = y, .colour = c, .style = Series::Style::Points, .thickness = 5});
    header.push_back("success_rate_" + s.label);
  }
  // Room on the right for the legend, which the plot puts in its top right corner, where the
  // curves of a successful run end.
  const double last = rounds.empty() ? 1.0 : std::max(1.0, double(rounds.back()));
  plot.x_range(0.0, last + std::max(1.0, 0.4 * last)).y_range(0.0, 105.0);
  if (!png.parent_path().empty()) std::filesystem::create_directories(png.parent_path());
  vision::write_png(png, plot.render({720, 420}));
  std::filesystem::path csv = png;
  csv.replace_extension(".csv");
  write_csv(csv, header, rows);
  return {png, csv};
}

}  // namespace seegrasp::report
