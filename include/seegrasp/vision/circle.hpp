#pragma once
// A detection reduced to a circle: the paper's "iconic" description of a ball-like object.
//
// Pixel convention (the whole library uses it): x to the right, y down, and integer coordinates
// at pixel *centres*, so pixel (column i, row j) covers [i - 0.5, i + 0.5] x [j - 0.5, j + 0.5]
// and a W x H image spans [-0.5, W - 0.5] x [-0.5, H - 0.5]. This is OpenCV's convention for
// moments and cv::Mat indexing. Boxes (cv::Rect2d) use the same coordinates: a box that covers
// pixels 10..19 exactly is {x = 9.5, width = 10}.
//
// Threading: everything here is a pure function; call from any thread.
#include <opencv2/core.hpp>
#include <optional>

namespace seegrasp::vision {

// A circle in the pixel coordinates of some image (say which one where it is used), with the
// elongation and direction of the detection's silhouette when it has one: a mask's second moments
// are those of an ellipse of the same area with semi-axes radius * sqrt(elongation) and
// radius / sqrt(elongation), its major axis at `angle`. The radius stays the equal-area one, so
// the size cue is the same whether the iconic image draws the disc or the ellipse.
struct Circle {
  cv::Point2d centre{0.0, 0.0};  // px
  double radius = 0.0;           // px
  double elongation = 1.0;       // >= 1: major over minor semi-axis; 1 = round (or unknown)
  // rad, in (-pi/2, pi/2]: the major axis's image angle, atan2(y, x) with x right and y down.
  // Meaningless when elongation is 1.
  double angle = 0.0;
};

// How a CV_8UC1 mask encodes the object.
enum class MaskEncoding {
  // The value is the pixel's coverage by the object, 0..255 (255 = fully covered). Anti-aliased
  // masks (the simulator's) carry sub-pixel information this way; a 0/255 binary mask (what
  // cv::inRange, cv::threshold or segment_color produce) is a special case.
  Coverage,
  // Any non-zero value is a fully covered pixel (for 0/1 label masks).
  Binary,
};

// The circle with the mask's centroid and the same area (radius = sqrt(area / pi)), both weighted
// by coverage, and the elongation and angle of its second central moments (elongation =
// sqrt(largest / smallest eigenvalue), at most kMaxElongation). Scans the whole mask once and
// allocates nothing.
// Returns std::nullopt when the mask has no object pixel at all.
// Throws ConfigError if the mask is empty or not CV_8UC1.
inline constexpr double kMaxElongation = 20.0;
std::optional<Circle> circle_from_mask(const cv::Mat& mask,
                                       MaskEncoding encoding = MaskEncoding::Coverage);

// The circle of a detector's bounding box: its centre, and the radius of the circle with the area
// of the inscribed ellipse, sqrt(width * height) / 2. For the box around an elliptic silhouette
// this equals circle_from_mask's equal-area radius, so a box and a mask of the same ball give
// the same iconic disc. A box carries no direction of its own: elongation 1.
// Throws ConfigError if a coordinate is not finite or the width or height is negative.
Circle circle_from_box(const cv::Rect2d& box);

}  // namespace seegrasp::vision
