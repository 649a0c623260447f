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

}  // namespace

cv::Mat annotate(const cv::Mat& image, const ServoFrame& frame, const cv::Mat& target,
                 double max_speed) {
  // Small frames are drawn enlarged (to at least kMinHeight rows) so the text stays readable;
  // every coordinate of the frame's detection is scaled with them.
  constexpr int kMinHeight = 480;
  const double k =
      image.rows < kMinHeight ? std::ceil(static_cast<double>(kMinHeight) / image.rows) : 1.0;
  const int w = static_cast<int>(image.cols * k), h = static_cast<int>(image.rows * k),
            side = h / 2;
  cv::Mat canvas(h, w + side, CV_8UC3, cv::Scalar(30, 30, 30));
  cv::Mat view = canvas(cv::Rect(0, 0, w, h));
  if (k == 1.0) {
    image.copyTo(view);
  } else {
    cv::resize(image, view, view.size(), 0, 0, cv::INTER_NEAREST);
  }
  // Pixel-centre coordinates scale about the first pixel's corner: x' = (x + 0.5) k - 0.5.
  const auto at = [k](cv::Point2d p) {
    return cv::Point2d((p.x + 0.5) * k - 0.5, (p.y + 0.5) * k - 0.5);
  };
  const int s = std::min(w, h);
  const double font = std::max(0.3, s / 900.0);
  const int thick = std::max(1, s / 250);

  // The square the iconic image is cut from (vision/iconic.hpp: the centre square).
  cv::rectangle(view, cv::Rect((w - s) / 2, (h - s) / 2, s, s), kGrey, thick, cv::LINE_AA);
  // The detection.
  if (frame.kind == vision::DetectionKind::Mask && !frame.mask.empty()) {
    cv::Mat mask = frame.mask;
    if (k != 1.0) cv::resize(frame.mask, mask, view.size(), 0, 0, cv::INTER_NEAREST);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(view, contours, -1, kGreen, thick, cv::LINE_AA);
  } else if (frame.kind == vision::DetectionKind::Box) {
    // Box corners are edges (x - 0.5 for the first pixel), not pixel centres.
    cv::rectangle(view, px(at({frame.box.x, frame.box.y})),
                  px(at({frame.box.x + frame.box.width, frame.box.y + frame.box.height})), kGreen,
                  thick, cv::LINE_AA);
  }
  if (frame.circle) {
    const cv::Point c = px(at(frame.circle->centre));
    cv::circle(view, c, std::max(1, static_cast<int>(frame.circle->radius * k)), kYellow, thick,
               cv::LINE_AA);
    cv::drawMarker(view, c, kYellow, cv::MARKER_CROSS, 4 * thick + 6, thick);
  }

  // The command: the in-plane velocity as an arrow from the image centre, the forward (z)
  // component as a bar at the left edge; full length = max_speed.
  const control::Command& c = frame.steady ? *frame.steady : frame.command;
  const Eigen::Vector3d v = c.camera_linear_velocity;
  const cv::Point2d centre((w - 1) / 2.0, (h - 1) / 2.0);
  const double reach = 0.45 * s / max_speed;
  const cv::Point2d tip = centre + cv::Point2d(v.x(), v.y()) * reach;
  if (cv::norm(tip - centre) >= 2.0) {
    cv::arrowedLine(view, px(centre), px(tip), kCyan, 2 * thick, cv::LINE_AA, 0, 0.2);
  } else {
    cv::circle(view, px(centre), 2 * thick, kCyan, cv::FILLED, cv::LINE_AA);
  }
  const int bar_x = std::max(4, s / 40), bar_w = std::max(4, s / 40), mid = h / 2;
  const int bar_len =
      static_cast<int>(std::lround(std::clamp(v.z() / max_speed, -1.0, 1.0) * 0.45 * h));
  cv::rectangle(view, cv::Rect(bar_x, static_cast<int>(0.05 * h), bar_w, static_cast<int>(0.9 * h)),
                kGrey, 1);
  if (bar_len != 0) {
    const int top = bar_len > 0 ? mid - bar_len : mid;
    cv::rectangle(view, cv::Rect(bar_x, top, bar_w, std::abs(bar_len)), bar_len > 0 ? kGreen : kRed,
                  cv::FILLED);
  }

  // Text.
  char line[160];
  const int dy = static_cast<int>(std::lround(30 * font)) + 4;
  int y = dy;
  std::snprintf(line, sizeof line, "%s%s: %s", frame.steady ? "settled, " : "",
                control::to_string(c.status), c.reason);
  const cv::Scalar status_colour = c.status == control::Status::Approaching ? kWhite
                                   : c.status == control::Status::Converged ? kGreen
                                                                            : kRed;
  label(view, line, {2 * bar_x + bar_w, y}, font, status_colour);
  y += dy;
  std::snprintf(line, sizeof line, "v = (%+.3f, %+.3f, %+.3f) m/s", v.x(), v.y(), v.z());
  label(view, line, {2 * bar_x + bar_w, y}, font, kWhite);
  y += dy;
  std::snprintf(line, sizeof line, "forward %+.3f m/s   width %.4f m", v.z(), c.gripper_width);
  label(view, line, {2 * bar_x + bar_w, y}, font, kWhite);
  std::snprintf(line, sizeof line, "frame %d  t %.2f s  detection: %s", frame.index, frame.time_s,
                frame.detection_reason);
  label(view, line, {2 * bar_x + bar_w, h - dy / 2}, font * 0.85, kWhite);

  // The controller's input and the target, stacked at the right.
  const auto panel = [&](const cv::Mat& m, int top, const char* name) {
    if (m.empty() || side < 8) return;
    cv::Mat bgr = as_bgr(m), scaled;
    cv::resize(bgr, scaled, cv::Size(side, side), 0, 0, cv::INTER_NEAREST);
    scaled.copyTo(canvas(cv::Rect(w, top, side, side)));
    label(canvas, name, {w + 4, top + dy}, font * 0.85, kYellow);
  };
  panel(frame.input, 0, "input");
  panel(target, side, "target");
  cv::line(canvas, {w, side}, {w + side, side}, kGrey, 1);
  return canvas;
}

}  // namespace seegrasp::servo
