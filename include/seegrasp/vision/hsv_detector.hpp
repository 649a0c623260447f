#pragma once
// The colour segmenter (color_segmentation.hpp) as a Detector, with what real images need: holes
// filled, the convex hull of the blob, and tracking (the blob nearest the previous detection
// rather than the largest, so a bigger object of the same colour entering the view does not steal
// the target). Also the two ways to get an HSV range: from text ("H1,H2,S,V") and from a sample
// image of the object.
//
// HSV numbers are OpenCV's 8-bit scale: hue = degrees / 2 in [0, 179], saturation and value in
// [0, 255].
// Threading: an HsvDetector tracks one stream; the free functions are pure.
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "seegrasp/vision/color_segmentation.hpp"
#include "seegrasp/vision/detector.hpp"

namespace seegrasp::vision {

struct HsvDetectorConfig {
  ColorSegmentationConfig segmentation{.fill_holes = true, .convex_hull = true};
  // Choose the blob nearest the previous frame's detection (after the first detection); off:
  // always the largest.
  bool track = true;
  // Throws ConfigError naming the field.
  void validate() const { segmentation.validate(); }
};

class HsvDetector final : public Detector {
 public:
  // Throws ConfigError if `config` does not validate.
  explicit HsvDetector(const HsvDetectorConfig& config);
  // Throws ConfigError if the frame's image is empty or not CV_8UC3. The frame's channel order
  // is used (CameraFrame::order), not the config's.
  DetectorResult detect(const CameraFrame& frame) override;
  void reset() override { previous_.reset(); }
  void track_from(cv::Point2d point) override { previous_ = point; }
  std::string describe() const override;
  const HsvDetectorConfig& config() const { return config_; }

 private:
  HsvDetectorConfig config_;
  std::optional<cv::Point2d> previous_;
  Segmentation last_;  // owns the mask the last result points at
};

// "H1,H2,S,V": hue in [H1, H2] (wrapping around 180 when H1 > H2, for red), saturation >= S and
// value >= V (the maxima 255). Throws ConfigError naming `where` and the expected form.
HsvRange parse_hsv_range(std::string_view text, std::string_view where);
// The inverse: "H1,H2,S,V" (the maxima are not written; they are 255 in parsed ranges).
std::string format_hsv_range(const HsvRange& range);

// The HSV range of an object from a sample image: the pixels inside `roi` (px, clipped to the
// image) that are coloured at all (saturation >= 60, value >= 40; grey background, black shadows
// and white highlights are not) give the object's hue as the circular mean of their hues; the
// range spans the 2nd to the 98th percentile of their hue around it, widened by 6 (12 degrees) on
// each side, at least 10 (20 degrees) and at most 30 (60 degrees) from the mean; the saturation minimum is half the 5th
// percentile of those pixels' saturation (at least 40), the value minimum 0.3 times that of their
// value (at least 30): the side of a round object away from the light is several times darker
// than a patch picked where it is well lit, and keeps its hue and saturation.
// Throws ConfigError if the image is not CV_8UC3, the ROI misses it, or fewer than
// max(20, 5 % of the ROI's pixels) are coloured.
HsvRange hsv_range_from_sample(const cv::Mat& image, const cv::Rect& roi,
                               ChannelOrder order = ChannelOrder::Bgr);

}  // namespace seegrasp::vision
