#pragma once
// A small colour segmenter for real photos of single-coloured objects (an orange, a red ball):
//   HSV range -> optional morphological opening -> one connected blob (the largest, or the one
//   nearest a given point: a tracker's previous detection) -> holes filled (a highlight or a
//   stem inside the object) -> optionally its convex hull (notches that highlights and shadows
//   cut into the edge of a convex object) -> 0/255 mask.
// The paper uses an off-the-shelf detector; this one's mask goes through the same iconic-image
// functions as any other detection. HsvDetector (hsv_detector.hpp) wraps it as a Detector, and
// hsv_range_from_sample picks a range from a sample image.
//
// Threading: pure function (OpenCV may use its own worker threads inside).
#include <opencv2/core.hpp>
#include <optional>

namespace seegrasp::vision {

// Channel order of a colour image: OpenCV's imread gives BGR, most other libraries RGB.
enum class ChannelOrder { Bgr, Rgb };

// An HSV box in OpenCV's 8-bit HSV scale: hue 0..179 (degrees / 2), saturation and value 0..255.
// If hue_min > hue_max the hue range wraps around 180 (red: hue_min = 170, hue_max = 10).
struct HsvRange {
  int hue_min = 0, hue_max = 179;
  int saturation_min = 0, saturation_max = 255;
  int value_min = 0, value_max = 255;
};

struct ColorSegmentationConfig {
  HsvRange range{};
  ChannelOrder channel_order = ChannelOrder::Bgr;
  int open_kernel_px = 3;  // elliptic opening kernel diameter (px) to drop speckle; 0 = none
  int min_area_px = 20;    // blobs with fewer pixels count as no object, >= 1
  bool fill_holes = true;  // fill the holes the kept blob encloses
  bool convex_hull = false;  // replace the kept blob by its convex hull
  // Throws ConfigError naming the field (hue in [0, 179], S/V in [0, 255], min <= max for S/V,
  // kernel >= 0, area >= 1).
  void validate() const;
};

struct Segmentation {
  cv::Mat mask;        // CV_8UC1, the image's size, 255 on the kept blob, 0 elsewhere
  bool found = false;  // false: no blob of min_area_px (mask all zero)
  int area_px = 0;     // pixels of the kept blob as found (before filling and hull)
  int blobs = 0;       // blobs of at least min_area_px in the range
  cv::Rect box;        // the kept blob's bounding box (px); empty when !found
};

// Keeps the blob (of at least min_area_px) whose centroid is nearest to `near` (px) when given,
// else the largest. Throws ConfigError for an invalid config or if `image` is empty or not
// CV_8UC3.
Segmentation segment_color(const cv::Mat& image, const ColorSegmentationConfig& config,
                           const std::optional<cv::Point2d>& near = std::nullopt);

}  // namespace seegrasp::vision
