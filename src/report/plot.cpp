#include "seegrasp/report/plot.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::report {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kReference(150, 150, 150);

// 1, 2 or 5 times a power of ten, close to range / target_ticks.
double nice_step(double range, int target_ticks) {
  if (!(range > 0) || !std::isfinite(range)) return 1.0;
  const double raw = range / target_ticks;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / power;
  const double nice = f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0;
  return nice * power;
}

std::string tick_label(double v, double step) {
  char buffer[32];
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buffer;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, const cv::Scalar& c,
          int thickness = 1) {
  cv::putText(img, s, at, kFont, scale, c, thickness, cv::LINE_AA);
}

cv::Size text_size(const std::string& s, double scale, int thickness = 1) {
  int baseline = 0;
  return cv::getTextSize(s, kFont, scale, thickness, &baseline);
}

void dashed_line(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& c, int thickness) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  const double dash = 8.0, gap = 6.0;
  for (double s = 0; s < length; s += dash + gap) {
    const double e = std::min(length, s + dash);
    const cv::Point2d p = a + (b - a) * (s / length), q = a + (b - a) * (e / length);
    cv::line(img, p, q, c, thickness, cv::LINE_AA);
  }
}

std::pair<double, double> data_range(const std::vector<Series>& series, bool x_axis) {
  double lo = INFINITY, hi = -INFINITY;
  for (const Series& s : series) {
    for (double v : x_axis ? s.x : s.y) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (!std::isfinite(lo)) return {0.0, 1.0};
  if (hi - lo < 1e-12) {
    const double pad = std::max(std::abs(lo) * 0.1, 1e-3);
    return {lo - pad, hi + pad};
  }
  return {lo, hi};
}

using Lines = std::vector<std::pair<double, std::string>>;

// The axis's fixed range, or the data's and the reference lines' widened to whole ticks.
std::pair<double, double> axis_range(const std::optional<std::pair<double, double>>& fixed,
                                     const std::vector<Series>& series, const Lines& lines,
                                     bool x_axis) {
  if (fixed) return *fixed;
  std::pair<double, double> r = data_range(series, x_axis);
  for (const auto& [v, label] : lines) {
    r.first = std::min(r.first, v);
    r.second = std::max(r.second, v);
  }
  const double step = nice_step(r.second - r.first, 5);
  return std::pair<double, double>{std::floor(r.first / step) * step,
                                   std::ceil(r.second / step) * step};
}

// The plot area in the image and the data ranges it shows.
struct Axes {
  cv::Rect area;
  double x0, x1, y0, y1;
  cv::Point2d px(double x, double y) const {
    return cv::Point2d(area.x + (x - x0) / (x1 - x0) * area.width,
                       area.y + area.height - (y - y0) / (y1 - y0) * area.height);
  }
};

void draw_grid(cv::Mat& img, const Axes& a) {
  const cv::Rect& area = a.area;
  const double xs = nice_step(a.x1 - a.x0, 6), ys = nice_step(a.y1 - a.y0, 5);
  for (double x = std::ceil(a.x0 / xs - 1e-9) * xs; x <= a.x1 + xs * 1e-9; x += xs) {
    const cv::Point2d p = a.px(x, a.y0);
    cv::line(img, {static_cast<int>(p.x), area.y}, {static_cast<int>(p.x), area.y + area.height},
             kGrid, 1);
    const std::string label = tick_label(x, xs);
    const cv::Size ts = text_size(label, 0.42);
    text(img, label, {static_cast<int>(p.x) - ts.width / 2, area.y + area.height + 18}, 0.42, kInk);
  }
  for (double y = std::ceil(a.y0 / ys - 1e-9) * ys; y <= a.y1 + ys * 1e-9; y += ys) {
    const cv::Point2d p = a.px(a.x0, y);
    cv::line(img, {area.x, static_cast<int>(p.y)}, {area.x + area.width, static_cast<int>(p.y)},
             kGrid, 1);
    const std::string label = tick_label(y, ys);
    const cv::Size ts = text_size(label, 0.42);
    text(img, label, {area.x - ts.width - 6, static_cast<int>(p.y) + ts.height / 2}, 0.42, kInk);
  }
  cv::rectangle(img, area, kInk, 1);
}

void draw_reference_lines(cv::Mat& img, const Axes& a, const Lines& h_lines, const Lines& v_lines) {
  cv::Mat clip = img(a.area);
  const cv::Point2d shift(-a.area.x, -a.area.y);
  for (const auto& [y, label] : h_lines) {
    if (y < a.y0 || y > a.y1) continue;
    dashed_line(clip, a.px(a.x0, y) + shift, a.px(a.x1, y) + shift, kReference, 1);
    if (!label.empty()) {
      text(img, label, cv::Point(a.area.x + 6, static_cast<int>(a.px(a.x0, y).y) - 5), 0.4,
           kReference);
    }
  }
  for (const auto& [x, label] : v_lines) {
    if (x < a.x0 || x > a.x1) continue;
    dashed_line(clip, a.px(x, a.y0) + shift, a.px(x, a.y1) + shift, kReference, 1);
    if (!label.empty()) {
      text(img, label, cv::Point(static_cast<int>(a.px(x, a.y1).x) + 4, a.area.y + 14), 0.4,
           kReference);
    }
  }
}

// The data, clipped to the plot area; a non-finite point breaks a line.
void draw_series(cv::Mat& img, const Axes& a, const std::vector<Series>& series) {
  cv::Mat clip = img(a.area);
  const cv::Point2d shift(-a.area.x, -a.area.y);
  for (const Series& s : series) {
    std::optional<cv::Point2d> previous;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        previous.reset();
        continue;
      }
      const cv::Point2d p = a.px(s.x[i], s.y[i]) + shift;
      if (s.style == Series::Style::Points) {
        cv::circle(clip, p, s.thickness, s.colour, cv::FILLED, cv::LINE_AA);
      } else if (previous) {
        if (s.style == Series::Style::Dashed) {
          dashed_line(clip, *previous, p, s.colour, s.thickness);
        } else {
          cv::line(clip, *previous, p, s.colour, s.thickness, cv::LINE_AA);
        }
      }
      previous = p;
    }
  }
}

// The title, the x label and the y label written sideways.
void draw_titles(cv::Mat& img, const cv::Rect& area, const std::string& title,
                 const std::string& x_label, const std::string& y_label) {
  const cv::Size size = img.size();
  const cv::Size title_size = text_size(title, 0.6, 1);
  text(img, title, {(size.width - title_size.width) / 2, 26}, 0.6, kInk, 1);
  const cv::Size xl = text_size(x_label, 0.48);
  text(img, x_label, {area.x + (area.width - xl.width) / 2, size.height - 12}, 0.48, kInk);
  if (y_label.empty()) return;
  const cv::Size yl = text_size(y_label, 0.48);
  cv::Mat label(yl.height + 10, yl.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  text(label, y_label, {2, yl.height + 3}, 0.48, kInk);
  cv::Mat turned;
  cv::rotate(label, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int yx = 6, yy = std::max(0, area.y + (area.height - turned.rows) / 2);
  if (yy + turned.rows <= img.rows && yx + turned.cols <= img.cols) {
    turned.copyTo(img(cv::Rect(yx, yy, turned.cols, turned.rows)));
  }
}

// The legend of the labelled series, top right inside the area.
void draw_legend(cv::Mat& img, const cv::Rect& area, const std::vector<Series>& series) {
  int rows = 0, widest = 0;
  for (const Series& s : series) {
    if (s.label.empty()) continue;
    ++rows;
    widest = std::max(widest, text_size(s.label, 0.42).width);
  }
  if (rows == 0) return;
  const int w = widest + 42, h = rows * 18 + 8;
  const cv::Rect box(area.x + area.width - w - 8, area.y + 8, w, h);
  cv::rectangle(img, box, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, box, kGrid, 1);
  int row = 0;
  for (const Series& s : series) {
    if (s.label.empty()) continue;
    const int y = box.y + 14 + row * 18;
    if (s.style == Series::Style::Points) {
      cv::circle(img, {box.x + 16, y - 4}, 4, s.colour, cv::FILLED, cv::LINE_AA);
    } else {
      cv::line(img, {box.x + 6, y - 4}, {box.x + 28, y - 4}, s.colour, 2, cv::LINE_AA);
    }
    text(img, s.label, {box.x + 34, y}, 0.42, kInk);
    ++row;
  }
}

}  // namespace

cv::Scalar palette(int index) {
  // Okabe-Ito, BGR: blue, orange, bluish green, vermillion, reddish purple, sky blue, yellow.
  static const cv::Scalar colours[] = {{178, 114, 0},  {0, 159, 230},   {115, 158, 0},
                                       {0, 94, 213},   {167, 121, 204}, {233, 180, 86},
                                       {66, 228, 240}, {0, 0, 0}};
  const int n = static_cast<int>(std::size(colours));
  return colours[((index % n) + n) % n];
}

Plot::Plot(std::string title, std::string x_label, std::string y_label)
    : title_(std::move(title)), x_label_(std::move(x_label)), y_label_(std::move(y_label)) {}

Plot& Plot::add(Series series) {
  if (series.x.size() != series.y.size()) {
    throw ConfigError("Plot::add: series \"" + series.label + "\" has " +
                      std::to_string(series.x.size()) + " x and " +
                      std::to_string(series.y.size()) + " y values: expected equal sizes");
  }
  series_.push_back(std::move(series));
  return *this;
}

Plot& Plot::x_range(double lo, double hi) {
  x_range_ = {lo, hi};
  return *this;
}

Plot& Plot::y_range(double lo, double hi) {
  y_range_ = {lo, hi};
  return *this;
}

Plot& Plot::h_line(double y, const std::string& label) {
  h_lines_.emplace_back(y, label);
  return *this;
}

Plot& Plot::v_line(double x, const std::string& label) {
  v_lines_.emplace_back(x, label);
  return *this;
}

cv::Mat Plot::render(cv::Size size) const {
  cv::Mat img(size, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 78, right = 18, top = 40, bottom = 52;
  const cv::Rect area(left, top, size.width - left - right, size.height - top - bottom);
  const auto [x0, x1] = axis_range(x_range_, series_, v_lines_, true);
  const auto [y0, y1] = axis_range(y_range_, series_, h_lines_, false);
  const Axes axes{area, x0, x1, y0, y1};
  draw_grid(img, axes);
  draw_reference_lines(img, axes, h_lines_, v_lines_);
  draw_series(img, axes, series_);
  draw_titles(img, axes.area, title_, x_label_, y_label_);
  draw_legend(img, axes.area, series_);
  return img;
}

cv::Mat hstack(const std::vector<cv::Mat>& panels) {
  int height = 0, width = 0;
  for (const cv::Mat& p : panels) {
    height = std::max(height, p.rows);
    width += p.cols;
  }
  cv::Mat out(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  int x = 0;
  for (const cv::Mat& p : panels) {
    p.copyTo(out(cv::Rect(x, 0, p.cols, p.rows)));
    x += p.cols;
  }
  return out;
}

cv::Mat vstack(const std::vector<cv::Mat>& panels) {
  int height = 0, width = 0;
  for (const cv::Mat& p : panels) {
    width = std::max(width, p.cols);
    height += p.rows;
  }
  cv::Mat out(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  int y = 0;
  for (const cv::Mat& p : panels) {
    p.copyTo(out(cv::Rect(0, y, p.cols, p.rows)));
    y += p.rows;
  }
  return out;
}

void write_csv(const std::filesystem::path& path, const std::vector<std::string>& header,
               const std::vector<std::vector<double>>& rows) {
  std::ostringstream out;
  for (std::size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
  out << "\n";
  char buffer[40];
  for (const std::vector<double>& row : rows) {
    if (row.size() != header.size()) {
      throw ConfigError(path.string() + ": a CSV row has " + std::to_string(row.size()) +
                        " values, expected " + std::to_string(header.size()));
    }
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (i) out << ",";
      if (std::isfinite(row[i])) {
        std::snprintf(buffer, sizeof buffer, "%.9g", row[i]);
        out << buffer;
      }
    }
    out << "\n";
  }
  write_file_atomically(path, out.str());
}

OrthographicView::OrthographicView(double azimuth_deg, double elevation_deg) {
  const double a = azimuth_deg * std::numbers::pi / 180.0;
  const double e = elevation_deg * std::numbers::pi / 180.0;
  // The viewer sits in direction `toward_` from the scene (azimuth about z from +x, raised by e).
  toward_ = Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  right_ = Eigen::Vector3d::UnitZ().cross(toward_).normalized();
  up_ = toward_.cross(right_);
}

Eigen::Vector2d OrthographicView::project(const Eigen::Vector3d& p) const {
  return {p.dot(right_), p.dot(up_)};
}

double OrthographicView::depth(const Eigen::Vector3d& p) const { return p.dot(toward_); }

ViewportMap::ViewportMap(const Eigen::Vector2d& low, const Eigen::Vector2d& high, cv::Size size,
                         int margin)
    : lo(low) {
  const Eigen::Vector2d span = (high - low).cwiseMax(1e-9);
  scale = std::min((size.width - 2.0 * margin) / span.x(), (size.height - 2.0 * margin) / span.y());
  // Centred in the image.
  origin =
      cv::Point2d(0.5 * (size.width - scale * span.x()), 0.5 * (size.height + scale * span.y()));
}

cv::Point2d ViewportMap::operator()(const Eigen::Vector2d& v) const {
  return {origin.x + scale * (v.x() - lo.x()), origin.y - scale * (v.y() - lo.y())};
}

}  // namespace seegrasp::report
