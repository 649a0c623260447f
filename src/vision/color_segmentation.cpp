#include "seegrasp/vision/color_segmentation.hpp"

#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {

void ColorSegmentationConfig::validate() const {
  constexpr const char* where = "ColorSegmentationConfig";
  auto in = [&](const char* field, int v, int lo, int hi) {
    if (v < lo || v > hi) {
      std::ostringstream rule;
      rule << "an integer in [" << lo << ", " << hi << "]";
      check::fail(where, field, v, rule.str());
    }
  };
  in("range.hue_min", range.hue_min, 0, 179);
  in("range.hue_max", range.hue_max, 0, 179);
  in("range.saturation_min", range.saturation_min, 0, 255);
  in("range.saturation_max", range.saturation_max, range.saturation_min, 255);
  in("range.value_min", range.value_min, 0, 255);
  in("range.value_max", range.value_max, range.value_min, 255);
  if (open_kernel_px < 0) check::fail(where, "open_kernel_px", open_kernel_px, "an integer >= 0");
  if (min_area_px < 1) check::fail(where, "min_area_px", min_area_px, "an integer >= 1");
}

Segmentation segment_color(const cv::Mat& image, const ColorSegmentationConfig& config,
                           const std::optional<cv::Point2d>& near) {
  config.validate();
  if (image.empty() || image.type() != CV_8UC3) {
    std::ostringstream out;
    out << "segment_color: image has type " << cv::typeToString(image.type())
        << ", expected a non-empty CV_8UC3 colour image";
    throw ConfigError(out.str());
  }
  cv::Mat hsv;
  cv::cvtColor(image, hsv,
               config.channel_order == ChannelOrder::Bgr ? cv::COLOR_BGR2HSV : cv::COLOR_RGB2HSV);
  const HsvRange& r = config.range;
  cv::Mat in_range;
  if (r.hue_min <= r.hue_max) {
    cv::inRange(hsv, cv::Scalar(r.hue_min, r.saturation_min, r.value_min),
                cv::Scalar(r.hue_max, r.saturation_max, r.value_max), in_range);
  } else {
    // Hue wraps at 180 (red): the union of [hue_min, 179] and [0, hue_max].
    cv::Mat high, low;
    cv::inRange(hsv, cv::Scalar(r.hue_min, r.saturation_min, r.value_min),
                cv::Scalar(179, r.saturation_max, r.value_max), high);
    cv::inRange(hsv, cv::Scalar(0, r.saturation_min, r.value_min),
                cv::Scalar(r.hue_max, r.saturation_max, r.value_max), low);
    cv::bitwise_or(high, low, in_range);
  }
  if (config.open_kernel_px > 1) {
    const cv::Mat kernel = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, cv::Size(config.open_kernel_px, config.open_kernel_px));
    cv::morphologyEx(in_range, in_range, cv::MORPH_OPEN, kernel);
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(in_range, labels, stats, centroids, 8, CV_32S);
  Segmentation result;
  result.mask = cv::Mat::zeros(image.size(), CV_8UC1);
  int best = 0, best_area = 0;
  double best_distance = 0.0;
  for (int label = 1; label < n; ++label) {  // label 0 is the background
    const int area = stats.at<int>(label, cv::CC_STAT_AREA);
    if (area < config.min_area_px) continue;
    ++result.blobs;
    if (near) {
      const cv::Point2d c(centroids.at<double>(label, 0), centroids.at<double>(label, 1));
      const double distance = cv::norm(c - *near);
      if (best == 0 || distance < best_distance) best = label, best_distance = distance;
    } else if (area > best_area) {
      best = label;  // ties: the first label wins
    }
    if (best == label) best_area = area;
  }
  if (best == 0) return result;
  result.mask.setTo(255, labels == best);
  if (config.fill_holes || config.convex_hull) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(result.mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    if (config.convex_hull) {
      std::vector<cv::Point> points, hull;
      for (const auto& c : contours) points.insert(points.end(), c.begin(), c.end());
      cv::convexHull(points, hull);
      cv::fillConvexPoly(result.mask, hull, cv::Scalar(255));
    } else {
      cv::drawContours(result.mask, contours, -1, cv::Scalar(255), cv::FILLED);
    }
  }
  result.found = true;
  result.area_px = best_area;
  result.box =
      cv::Rect(stats.at<int>(best, cv::CC_STAT_LEFT), stats.at<int>(best, cv::CC_STAT_TOP),
               stats.at<int>(best, cv::CC_STAT_WIDTH), stats.at<int>(best, cv::CC_STAT_HEIGHT));
  return result;
}

}  // namespace seegrasp::vision
