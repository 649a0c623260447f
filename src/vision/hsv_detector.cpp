#include "seegrasp/vision/hsv_detector.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "seegrasp/core/comma_list.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {

HsvDetector::HsvDetector(const HsvDetectorConfig& config) : config_(config) { config_.validate(); }

DetectorResult HsvDetector::detect(const CameraFrame& frame) {
  if (frame.image.empty() || frame.image.type() != CV_8UC3) {
    throw ConfigError("HsvDetector: the frame's image has type " +
                      cv::typeToString(frame.image.type()) +
                      ", expected a non-empty CV_8UC3 colour image");
  }
  ColorSegmentationConfig c = config_.segmentation;
  c.channel_order = frame.order;
  last_ = segment_color(frame.image, c, config_.track ? previous_ : std::nullopt);
  DetectorResult r;
  r.mask = last_.mask;
  r.encoding = MaskEncoding::Binary;
  if (!last_.found) {
    r.reason = "no blob in the HSV range";
    return r;
  }
  r.kind = DetectionKind::Mask;
  r.box = cv::Rect2d(last_.box.x - 0.5, last_.box.y - 0.5, last_.box.width, last_.box.height);
  r.reason = "detected";
  if (const std::optional<Circle> circle = r.circle()) previous_ = circle->centre;
  return r;
}

std::string HsvDetector::describe() const {
  return "hsv:" + format_hsv_range(config_.segmentation.range);
}

HsvRange parse_hsv_range(std::string_view text, std::string_view where) {
  int v[4];
  int count = 0;
  const auto fail = [&](const std::string& why) {
    throw ConfigError(std::string(where) + " = \"" + std::string(text) + "\": " + why +
                      " (expected H1,H2,S,V: hue from H1 to H2 in [0, 179], wrapping when H1 > "
                      "H2, saturation >= S and value >= V in [0, 255], e.g. 5,25,120,60)");
  };
  for (const std::string_view item : comma_list(text)) {
    if (count == 4) fail("more than four numbers");
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), v[count]);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size()) {
      // Appended, not "\"" + std::string: GCC 12 warns falsely (-Wrestrict, its bug 105329).
      fail(std::string(1, '"').append(item).append("\" is not an integer"));
    }
    ++count;
  }
  if (count != 4) fail("fewer than four numbers");
  if (v[0] < 0 || v[0] > 179 || v[1] < 0 || v[1] > 179) fail("a hue is outside [0, 179]");
  if (v[2] < 0 || v[2] > 255 || v[3] < 0 || v[3] > 255) fail("S or V is outside [0, 255]");
  return HsvRange{.hue_min = v[0], .hue_max = v[1], .saturation_min = v[2], .value_min = v[3]};
}

std::string format_hsv_range(const HsvRange& r) {
  std::ostringstream out;
  out << r.hue_min << "," << r.hue_max << "," << r.saturation_min << "," << r.value_min;
  return out.str();
}

HsvRange hsv_range_from_sample(const cv::Mat& image, const cv::Rect& roi, ChannelOrder order) {
  if (image.empty() || image.type() != CV_8UC3) {
    throw ConfigError("hsv_range_from_sample: image has type " + cv::typeToString(image.type()) +
                      ", expected a non-empty CV_8UC3 colour image");
  }
  const cv::Rect r = roi & cv::Rect(0, 0, image.cols, image.rows);
  if (r.empty()) {
    std::ostringstream out;
    out << "hsv_range_from_sample: region " << roi.x << "," << roi.y << "," << roi.width << ","
        << roi.height << " lies outside the " << image.cols << "x" << image.rows << " image";
    throw ConfigError(out.str());
  }
  cv::Mat hsv;
  cv::cvtColor(image(r), hsv, order == ChannelOrder::Bgr ? cv::COLOR_BGR2HSV : cv::COLOR_RGB2HSV);
  std::vector<double> hue, sat, val;
  double sx = 0, sy = 0;
  for (int y = 0; y < hsv.rows; ++y) {
    for (int x = 0; x < hsv.cols; ++x) {
      const cv::Vec3b p = hsv.at<cv::Vec3b>(y, x);
      if (p[1] < 60 || p[2] < 40) continue;
      const double angle = p[0] * std::numbers::pi / 90.0;  // hue 0..180 -> 0..2 pi
      sx += std::cos(angle);
      sy += std::sin(angle);
      hue.push_back(p[0]);
      sat.push_back(p[1]);
      val.push_back(p[2]);
    }
  }
  const std::size_t needed = std::max<std::size_t>(20, r.area() / 20);
  if (hue.size() < needed) {
    throw ConfigError("hsv_range_from_sample: only " + std::to_string(hue.size()) + " of the " +
                      std::to_string(r.area()) +
                      " pixels in the region are coloured (saturation >= 60, value >= 40), "
                      "expected at least " +
                      std::to_string(needed) + ": put the region on the object");
  }
  double mean = std::atan2(sy, sx) * 90.0 / std::numbers::pi;  // hue units
  if (mean < 0) mean += 180.0;
  // Signed hue differences from the mean, in (-90, 90].
  std::vector<double> diff(hue.size());
  for (std::size_t i = 0; i < hue.size(); ++i) {
    double d = hue[i] - mean;
    if (d > 90) d -= 180;
    if (d <= -90) d += 180;
    diff[i] = d;
  }
  const auto quantile = [](std::vector<double> v, double q) {
    const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  };
  // The sample's spread widened by 6 (12 deg), at least 10 (20 deg) and at most 30 each side.
  const double lo = std::clamp(quantile(diff, 0.02) - 6.0, -30.0, -10.0);
  const double hi = std::clamp(quantile(diff, 0.98) + 6.0, 10.0, 30.0);
  const auto wrap = [](double h) {
    int v = static_cast<int>(std::lround(h));
    return ((v % 180) + 180) % 180;
  };
  HsvRange out;
  out.hue_min = wrap(mean + lo);
  out.hue_max = wrap(mean + hi);
  out.saturation_min = std::max(40, static_cast<int>(0.5 * quantile(sat, 0.05)));
  out.value_min = std::max(30, static_cast<int>(0.3 * quantile(val, 0.05)));
  return out;
}

}  // namespace seegrasp::vision
