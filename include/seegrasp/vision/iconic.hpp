#pragma once
// The paper's iconic image: every detection of the object, in simulation and on the robot, becomes
// a filled white disc on black at the network's input size. This is the ONE place where that
// happens, so what the network sees in simulation is exactly what it sees on the robot.
//
//   detection (mask | box | circle, in source-image pixels)
//     -> Circle in source pixels          (circle.hpp)
//     -> Circle in iconic pixels          (SourceCrop: centre square crop, then scale)
//     -> anti-aliased disc, size x size, 1 or 3 equal channels, 0 = black, 255 = white
//
// Source images of another size or shape: the central square of side min(W, H) is kept and scaled
// (isotropically) to the network's input size. A 640x480 camera image thus loses 80 columns on
// each side; a disc stays a disc (a plain resize to a square would squash it). In simulation the
// camera image is already square, so only the scale applies. The square crop of a camera with a
// horizontal field of view h has the field of view 2 atan(tan(h/2) * min(W,H) / W) across its
// side: set the simulated camera's FOV to that number.
//
// "No detection" is a state, not an exception: an empty mask, a disc too small or entirely outside
// the crop, or non-finite/negative detection values give a black image and a status that says why.
// Functions throw only for programming errors: an invalid IconicConfig (ConfigError) or a mask of
// the wrong type (ConfigError).
//
// Threading: pure functions; concurrent calls with different output buffers are safe.
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/iconic_shape.hpp"

namespace seegrasp::vision {

// The network's input image.
struct IconicConfig {
  int size = 224;              // px, width = height of the iconic image, in [8, 4096]
  int channels = 1;            // 1 (gray) or 3 (three equal channels, so RGB = BGR)
  double min_radius_px = 1.0;  // px in the iconic image; a smaller disc is "too small", >= 0
  IconicShape shape = IconicShape::Disc;  // iconic_shape.hpp
  double min_elongation = 1.15;  // Ellipse only: the least elongation drawn as one, in [1, 20]
  // Throws ConfigError naming the field.
  void validate() const;
};

enum class DetectionStatus : std::uint8_t {
  Detected,      // the disc was drawn
  Empty,         // the mask has no object pixel
  TooSmall,      // radius in the iconic image < IconicConfig::min_radius_px
  OutOfView,     // the disc lies entirely outside the iconic image (outside the centre crop)
  InvalidInput,  // non-finite centre/radius/box, negative radius/size, or an empty source size
};

// A short static text for logs and JSON: "detected", "empty", "too small", "out of view",
// "invalid input".
const char* to_string(DetectionStatus status);

// What one conversion found. `source` and `iconic` are meaningful when status is Detected,
// TooSmall or OutOfView (they say where the object was); otherwise they are zero.
struct Detection {
  DetectionStatus status = DetectionStatus::Empty;
  Circle source;  // px, source-image coordinates
  Circle iconic;  // px, iconic-image coordinates
  bool detected() const { return status == DetectionStatus::Detected; }
};

// The centre-square-crop-and-scale mapping from a source image to the iconic image.
struct SourceCrop {
  double offset_x = 0.0;  // px, source column of the crop's left edge (edge, not pixel centre)
  double offset_y = 0.0;  // px, source row of the crop's top edge
  double scale = 1.0;     // iconic px per source px

  // The crop for `source` (width and height > 0) and an iconic image of `size` px.
  static SourceCrop for_sizes(cv::Size source, int size);
  cv::Point2d to_iconic(cv::Point2d source_px) const;
  Circle to_iconic(const Circle& source_circle) const;
};

// ---- Rendering into a caller's buffer (the control tick's path) ----
// `out` is (re)created as size x size CV_8UC(channels) only if it is not already that; once it is,
// these calls allocate nothing and touch nothing outside `out`. On any status other than Detected,
// `out` is all black.

// From a circle in the pixel coordinates of a source image of size `source`.
Detection render_iconic_from_circle(const Circle& circle, cv::Size source,
                                    const IconicConfig& config, cv::Mat& out);

// From a detection that may be absent: std::nullopt gives status Empty and a black image.
Detection render_iconic_from_detection(const std::optional<Circle>& circle, cv::Size source,
                                       const IconicConfig& config, cv::Mat& out);

// From a segmentation mask (CV_8UC1, the source image's size): centroid and equal-area radius
// weighted by coverage (see circle_from_mask). Throws ConfigError if the mask is empty or not
// CV_8UC1.
Detection render_iconic_from_mask(const cv::Mat& mask, const IconicConfig& config, cv::Mat& out,
                                  MaskEncoding encoding = MaskEncoding::Coverage);

// From a detector's bounding box in a source image of size `source` (see circle_from_box).
Detection render_iconic_from_box(const cv::Rect2d& box, cv::Size source, const IconicConfig& config,
                                 cv::Mat& out);

// Draws an anti-aliased white disc (already in iconic coordinates) onto black. Each pixel's value
// is 255 * clamp(radius + 0.5 - distance(pixel centre, centre), 0, 1): the disc's area is
// pi * (radius^2 + 1/12), so re-measuring it with circle_from_mask gives back the centre and the
// radius to within 1/(24 * radius) px. With elongation > 1 it draws the ellipse instead
// (semi-axes radius * sqrt(elongation) and radius / sqrt(elongation), major axis at `angle`),
// its edge anti-aliased by the first-order distance to the boundary. Only the rows and columns
// the shape touches are computed; the rest is cleared with memset. `out` must already be
// CV_8UC1 or CV_8UC3 (any size); throws ConfigError otherwise.
void draw_disc(const Circle& iconic_circle, cv::Mat& out);

// ---- Allocating conveniences (tools, tests, dataset code) ----
struct IconicImage {
  cv::Mat image;  // size x size, CV_8UC(channels)
  Detection detection;
};
IconicImage iconic_from_circle(const Circle& circle, cv::Size source,
                               const IconicConfig& config = {});
IconicImage iconic_from_mask(const cv::Mat& mask, const IconicConfig& config = {},
                             MaskEncoding encoding = MaskEncoding::Coverage);
IconicImage iconic_from_box(const cv::Rect2d& box, cv::Size source,
                            const IconicConfig& config = {});

}  // namespace seegrasp::vision
