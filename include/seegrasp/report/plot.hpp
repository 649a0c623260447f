#pragma once
// A small line/scatter plot drawn with OpenCV (cv::line, cv::putText), enough for the paper's
// figures without a plotting dependency: axes with "nice" ticks, a grid, a legend, several
// series. Plus a CSV writer (atomic; PNGs go through vision::write_png) and an orthographic 3D
// projection for trajectory figures and the video's external view.
//
//   report::Plot p("Synergy", "distance to grasp (cm)", "s = v_g / v_a");
//   p.add({.label = "policy", .x = d, .y = s, .colour = report::palette(0)});
//   vision::write_png("synergy.png", p.render());
//
// Threading: values; render() is const.
#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace seegrasp::report {

struct Series {
  std::string label;           // "" = not in the legend
  std::vector<double> x, y;    // same size; non-finite points break the line
  cv::Scalar colour{0, 0, 0};  // BGR
  enum class Style { Line, Points, Dashed } style = Style::Line;
  int thickness = 2;  // px (points: radius)
};

// A distinct, colour-blind-friendly colour (Okabe-Ito), BGR, cycling.
cv::Scalar palette(int index);

class Plot {
 public:
  Plot(std::string title, std::string x_label, std::string y_label);
  Plot& add(Series series);
  // Fixed ranges; otherwise the data's, padded to nice ticks.
  Plot& x_range(double lo, double hi);
  Plot& y_range(double lo, double hi);
  // A horizontal or vertical reference line (dashed, grey), e.g. the object's width.
  Plot& h_line(double y, const std::string& label = "");
  Plot& v_line(double x, const std::string& label = "");
  // The figure as a CV_8UC3 image (white background).
  cv::Mat render(cv::Size size = {720, 440}) const;

 private:
  std::string title_, x_label_, y_label_;
  std::vector<Series> series_;
  std::optional<std::pair<double, double>> x_range_, y_range_;
  std::vector<std::pair<double, std::string>> h_lines_, v_lines_;
};

// Panels side by side (same height: padded) or stacked (same width: padded), white padding.
cv::Mat hstack(const std::vector<cv::Mat>& panels);
cv::Mat vstack(const std::vector<cv::Mat>& panels);

// A CSV with a header row; numbers with up to 9 significant digits, non-finite as empty fields.
// Written atomically. Throws FileError naming the path, ConfigError if a row has the wrong size.
void write_csv(const std::filesystem::path& path, const std::vector<std::string>& header,
               const std::vector<std::vector<double>>& rows);

// Orthographic view of base-frame points from a viewer in direction (azimuth about base z from
// +x, raised by elevation) from the scene. project() gives view-plane coordinates in metres
// (u right, v up, base z stays upright) and depth() the distance toward the viewer (larger =
// closer), for painter's ordering.
class OrthographicView {
 public:
  OrthographicView(double azimuth_deg, double elevation_deg);
  Eigen::Vector2d project(const Eigen::Vector3d& p) const;
  double depth(const Eigen::Vector3d& p) const;

 private:
  Eigen::Vector3d right_, up_, toward_;
};

// Maps view-plane metres to pixels so that [lo, hi] fits in `size` with `margin` px.
struct ViewportMap {
  ViewportMap(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, cv::Size size, int margin);
  cv::Point2d operator()(const Eigen::Vector2d& v) const;
  double scale = 1.0;  // px per metre
  Eigen::Vector2d lo;
  cv::Point2d origin;
};

}  // namespace seegrasp::report
