#include "seegrasp/servo/annotation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seegrasp/vision/iconic.hpp"

namespace seegrasp::servo {

namespace {

const cv::Scalar kGreen(60, 220, 60), kYellow(0, 220, 255), kRed(60, 60, 230),
    kWhite(255, 255, 255), kGrey(150, 150, 150), kCyan(255, 220, 0);

cv::Mat as_bgr(const cv::Mat& m) {
  cv::Mat out;
  if (m.channels() == 1) {
    cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  } else {
    out = m.clone();
  }
  return out;
}

// Text with a dark outline, readable on any background.
void label(cv::Mat& img, const std::string& text, cv::Point at, double scale, const cv::Scalar& c) {
  const int t = std::max(1, static_cast<int>(std::lround(scale * 2)));
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), t + 2,
              cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, c, t, cv::LINE_AA);
}

cv::Point px(cv::Point2d p) {  // pixel-centre coordinates -> the drawing's integer pixel
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

// Small frames are drawn enlarged (to at least kMinHeight rows) so the text stays readable;
// every coordinate of the frame's detection is scaled with them.
struct Layout {
  static constexpr int kMinHeight = 480;
  double k;        // enlargement
  int w, h, side;  // the view's size; the side panels' size
  int s;           // the view's shorter side
  double font;
  int thick;
  int bar_x, bar_w;  // the forward bar, left of the text

  explicit Layout(const cv::Mat& image)
      : k(image.rows < kMinHeight ? std::ceil(static_cast<double>(kMinHeight) / image.rows) : 1.0),
        w(static_cast<int>(image.cols * k)),
        h(static_cast<int>(image.rows * k)),
        side(h / 2),
        s(std::min(w, h)),
        font(std::max(0.3, s / 900.0)),
        thick(std::max(1, s / 250)),
        bar_x(std::max(4, s / 40)),
        bar_w(std::max(4, s / 40)) {}

  // Pixel-centre coordinates scale about the first pixel's corner: x' = (x + 0.5) k - 0.5.
  cv::Point2d at(cv::Point2d p) const {
    return cv::Point2d((p.x + 0.5) * k - 0.5, (p.y + 0.5) * k - 0.5);
  }
};

void draw_detection(const Layout& l, const ServoFrame& frame, cv::Mat& view) {
  // The square the iconic image is cut from (vision/iconic.hpp: the centre square).
  cv::rectangle(view, cv::Rect((l.w - l.s) / 2, (l.h - l.s) / 2, l.s, l.s), kGrey, l.thick,
                cv::LINE_AA);
  if (frame.kind == vision::DetectionKind::Mask && !frame.mask.empty()) {
    cv::Mat mask = frame.mask;
    if (l.k != 1.0) cv::resize(frame.mask, mask, view.size(), 0, 0, cv::INTER_NEAREST);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(view, contours, -1, kGreen, l.thick, cv::LINE_AA);
  } else if (frame.kind == vision::DetectionKind::Box) {
    // Box corners are edges (x - 0.5 for the first pixel), not pixel centres.
    cv::rectangle(view, px(l.at({frame.box.x, frame.box.y})),
                  px(l.at({frame.box.x + frame.box.width, frame.box.y + frame.box.height})), kGreen,
                  l.thick, cv::LINE_AA);
  }
  if (frame.circle) {
    const cv::Point c = px(l.at(frame.circle->centre));
    cv::circle(view, c, std::max(1, static_cast<int>(frame.circle->radius * l.k)), kYellow, l.thick,
               cv::LINE_AA);
    cv::drawMarker(view, c, kYellow, cv::MARKER_CROSS, 4 * l.thick + 6, l.thick);
  }
}

// The command: the in-plane velocity as an arrow from the image centre, the forward (z)
// component as a bar at the left edge; full length = max_speed.
void draw_command(const Layout& l, const Eigen::Vector3d& v, double max_speed, cv::Mat& view) {
  const cv::Point2d centre((l.w - 1) / 2.0, (l.h - 1) / 2.0);
  const double reach = 0.45 * l.s / max_speed;
  const cv::Point2d tip = centre + cv::Point2d(v.x(), v.y()) * reach;
  if (cv::norm(tip - centre) >= 2.0) {
    cv::arrowedLine(view, px(centre), px(tip), kCyan, 2 * l.thick, cv::LINE_AA, 0, 0.2);
  } else {
    cv::circle(view, px(centre), 2 * l.thick, kCyan, cv::FILLED, cv::LINE_AA);
  }
  const int h = l.h, mid = h / 2;
  const int bar_len =
      static_cast<int>(std::lround(std::clamp(v.z() / max_speed, -1.0, 1.0) * 0.45 * h));
  cv::rectangle(view,
                cv::Rect(l.bar_x, static_cast<int>(0.05 * h), l.bar_w, static_cast<int>(0.9 * h)),
                kGrey, 1);
  if (bar_len != 0) {
    const int top = bar_len > 0 ? mid - bar_len : mid;
    cv::rectangle(view, cv::Rect(l.bar_x, top, l.bar_w, std::abs(bar_len)),
                  bar_len > 0 ? kGreen : kRed, cv::FILLED);
  }
}

// The status, the velocity and the width at the top; the frame's time and detection at the
// bottom. Returns the line spacing.
int draw_text(const Layout& l, const ServoFrame& frame, const control::Command& c, cv::Mat& view) {
  const Eigen::Vector3d v = c.camera_linear_velocity;
  char line[160];
  const int dy = static_cast<int>(std::lround(30 * l.font)) + 4;
  const int x = 2 * l.bar_x + l.bar_w;
  int y = dy;
  std::snprintf(line, sizeof line, "%s%s: %s", frame.steady ? "settled, " : "",
                control::to_string(c.status), c.reason);
  const cv::Scalar status_colour = c.status == control::Status::Approaching ? kWhite
                                   : c.status == control::Status::Converged ? kGreen
                                                                            : kRed;
  label(view, line, {x, y}, l.font, status_colour);
  y += dy;
  std::snprintf(line, sizeof line, "v = (%+.3f, %+.3f, %+.3f) m/s", v.x(), v.y(), v.z());
  label(view, line, {x, y}, l.font, kWhite);
  y += dy;
  std::snprintf(line, sizeof line, "forward %+.3f m/s   width %.4f m", v.z(), c.gripper_width);
  label(view, line, {x, y}, l.font, kWhite);
  std::snprintf(line, sizeof line, "frame %d  t %.2f s  detection: %s", frame.index, frame.time_s,
                frame.detection_reason);
  label(view, line, {x, l.h - dy / 2}, l.font * 0.85, kWhite);
  return dy;
}

// An image enlarged into the side panel at `top` with its name (nothing if empty).
void draw_panel(const Layout& l, const cv::Mat& m, int top, const char* name, int dy,
                cv::Mat& canvas) {
  if (m.empty() || l.side < 8) return;
  cv::Mat bgr = as_bgr(m), scaled;
  cv::resize(bgr, scaled, cv::Size(l.side, l.side), 0, 0, cv::INTER_NEAREST);
  scaled.copyTo(canvas(cv::Rect(l.w, top, l.side, l.side)));
  label(canvas, name, {l.w + 4, top + dy}, l.font * 0.85, kYellow);
}

}  // namespace

cv::Mat annotate(const cv::Mat& image, const ServoFrame& frame, const cv::Mat& target,
                 double max_speed) {
  const Layout l(image);
  cv::Mat canvas(l.h, l.w + l.side, CV_8UC3, cv::Scalar(30, 30, 30));
  cv::Mat view = canvas(cv::Rect(0, 0, l.w, l.h));
  if (l.k == 1.0) {
    image.copyTo(view);
  } else {
    cv::resize(image, view, view.size(), 0, 0, cv::INTER_NEAREST);
  }
  draw_detection(l, frame, view);
  const control::Command& c = frame.steady ? *frame.steady : frame.command;
  draw_command(l, c.camera_linear_velocity, max_speed, view);
  const int dy = draw_text(l, frame, c, view);
  // The controller's input and the target, stacked at the right.
  draw_panel(l, frame.input, 0, "input", dy, canvas);
  draw_panel(l, target, l.side, "target", dy, canvas);
  cv::line(canvas, {l.w, l.side}, {l.w + l.side, l.side}, kGrey, 1);
  return canvas;
}

}  // namespace seegrasp::servo
