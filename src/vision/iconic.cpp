#include "seegrasp/vision/iconic.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {

void IconicConfig::validate() const {
  if (size < 8 || size > 4096) check::fail("IconicConfig", "size", size, "an integer in [8, 4096]");
  if (channels != 1 && channels != 3) check::fail("IconicConfig", "channels", channels, "1 or 3");
  check::non_negative("IconicConfig", "min_radius_px", min_radius_px);
  check::in_range("IconicConfig", "min_elongation", min_elongation, 1.0, kMaxElongation);
}

const char* to_string(DetectionStatus status) {
  switch (status) {
    case DetectionStatus::Detected:
      return "detected";
    case DetectionStatus::Empty:
      return "empty";
    case DetectionStatus::TooSmall:
      return "too small";
    case DetectionStatus::OutOfView:
      return "out of view";
    case DetectionStatus::InvalidInput:
      return "invalid input";
  }
  return "unknown";
}

SourceCrop SourceCrop::for_sizes(cv::Size source, int size) {
  if (source.width <= 0 || source.height <= 0 || size <= 0) {
    std::ostringstream out;
    out << "SourceCrop::for_sizes: source " << source.width << "x" << source.height
        << ", iconic size " << size << ": expected positive sizes";
    throw ConfigError(out.str());
  }
  const int side = std::min(source.width, source.height);
  SourceCrop crop;
  crop.offset_x = 0.5 * (source.width - side);
  crop.offset_y = 0.5 * (source.height - side);
  crop.scale = static_cast<double>(size) / side;
  return crop;
}

cv::Point2d SourceCrop::to_iconic(cv::Point2d p) const {
  // Pixel centres sit half a pixel inside the edges: shift to edge coordinates, crop, scale, and
  // shift back, so the centre of the source crop maps to the centre of the iconic image.
  return {(p.x + 0.5 - offset_x) * scale - 0.5, (p.y + 0.5 - offset_y) * scale - 0.5};
}

Circle SourceCrop::to_iconic(const Circle& c) const {
  return Circle{to_iconic(c.centre), c.radius * scale, c.elongation, c.angle};
}

namespace {

void prepare(const IconicConfig& config, cv::Mat& out) {
  config.validate();
  out.create(config.size, config.size, CV_MAKETYPE(CV_8U, config.channels));
}

void clear(cv::Mat& out) {
  const std::size_t row_bytes = static_cast<std::size_t>(out.cols) * out.elemSize();
  if (out.isContinuous()) {
    std::memset(out.data, 0, row_bytes * out.rows);
  } else {
    for (int r = 0; r < out.rows; ++r) std::memset(out.ptr(r), 0, row_bytes);
  }
}

bool finite_circle(const Circle& c) {
  return std::isfinite(c.centre.x) && std::isfinite(c.centre.y) && std::isfinite(c.radius) &&
         c.radius >= 0 && std::isfinite(c.elongation) && c.elongation >= 1.0 &&
         std::isfinite(c.angle);
}

// The disc can light a pixel only if it reaches within half a pixel of it: the image square
// [-0.5, size - 0.5]^2 grown by nothing more (coverage is zero at radius + 0.5 from the centre).
// An ellipse is bounded by the circle of its major semi-axis (conservative: an ellipse beside
// a corner may count as in view with nothing lit, and is then drawn as nothing).
bool touches_image(const Circle& c, int size) {
  const double lo = 0.0, hi = size - 1.0;
  const double dx = c.centre.x < lo ? lo - c.centre.x : (c.centre.x > hi ? c.centre.x - hi : 0.0);
  const double dy = c.centre.y < lo ? lo - c.centre.y : (c.centre.y > hi ? c.centre.y - hi : 0.0);
  const double reach = c.radius * std::sqrt(c.elongation) + 0.5;
  return dx * dx + dy * dy < reach * reach;
}

Detection finish(const Circle& source_circle, cv::Size source, const IconicConfig& config,
                 cv::Mat& out) {
  Detection d;
  if (!finite_circle(source_circle) || source.width <= 0 || source.height <= 0) {
    d.status = DetectionStatus::InvalidInput;
    clear(out);
    return d;
  }
  d.source = source_circle;
  d.iconic = SourceCrop::for_sizes(source, config.size).to_iconic(source_circle);
  d.iconic.elongation = std::min(d.iconic.elongation, kMaxElongation);
  if (config.shape == IconicShape::Disc || d.iconic.elongation < config.min_elongation) {
    d.iconic.elongation = 1.0;  // what is drawn: the disc
    d.iconic.angle = 0.0;
  }
  if (d.iconic.radius < config.min_radius_px || d.iconic.radius <= 0.0) {
    d.status = DetectionStatus::TooSmall;
  } else if (!touches_image(d.iconic, config.size)) {
    d.status = DetectionStatus::OutOfView;
  } else {
    d.status = DetectionStatus::Detected;
  }
  if (d.detected()) {
    draw_disc(d.iconic, out);
  } else {
    clear(out);
  }
  return d;
}

inline std::uint8_t coverage_byte(double coverage) {
  coverage = std::clamp(coverage, 0.0, 1.0);
  return static_cast<std::uint8_t>(coverage * 255.0 + 0.5);
}

// v (a whole number) as an index in [-1, n]: -1 and n stand for "before" and "past" the image.
int pixel_index(double v, int n) {
  return static_cast<int>(std::clamp(v, -1.0, static_cast<double>(n)));
}

// The ellipse of draw_disc's contract. The coverage of a pixel is 0.5 minus its signed distance
// to the boundary, that distance taken to first order: (rho - 1) / |grad rho| with rho the
// ellipse's normalised radius; exact on a circle, within a few percent of a pixel at the
// elongations a box shows.
void draw_ellipse(const Circle& c, cv::Mat& out) {
  const int channels = out.channels();
  const double root = std::sqrt(std::min(c.elongation, kMaxElongation));
  const double a = c.radius * root, b = c.radius / root;  // semi-axes, px
  const double cos_a = std::cos(c.angle), sin_a = std::sin(c.angle);
  // The axis-aligned half extents of the ellipse, grown by the half pixel of its edge.
  const double half_w = std::sqrt(a * a * cos_a * cos_a + b * b * sin_a * sin_a) + 0.5;
  const double half_h = std::sqrt(a * a * sin_a * sin_a + b * b * cos_a * cos_a) + 0.5;
  const int row_lo = std::max(0, pixel_index(std::ceil(c.centre.y - half_h), out.rows));
  const int row_hi = std::min(out.rows - 1, pixel_index(std::floor(c.centre.y + half_h), out.rows));
  const int col_lo = std::max(0, pixel_index(std::ceil(c.centre.x - half_w), out.cols));
  const int col_hi = std::min(out.cols - 1, pixel_index(std::floor(c.centre.x + half_w), out.cols));
  for (int row = row_lo; row <= row_hi; ++row) {
    const double dy = row - c.centre.y;
    std::uint8_t* p = out.ptr<std::uint8_t>(row);
    for (int col = col_lo; col <= col_hi; ++col) {
      const double dx = col - c.centre.x;
      const double u = (dx * cos_a + dy * sin_a) / a;   // along the major axis, in semi-axes
      const double v = (-dx * sin_a + dy * cos_a) / b;  // along the minor axis
      const double rho = std::sqrt(u * u + v * v);
      double distance;  // px, signed: < 0 inside
      if (rho < 1e-9) {
        distance = -b;
      } else {
        const double gu = u / (a * rho), gv = v / (b * rho);  // grad rho, 1/px
        distance = (rho - 1.0) / std::sqrt(gu * gu + gv * gv);
      }
      const std::uint8_t value = coverage_byte(0.5 - distance);
      if (value == 0) continue;
      std::uint8_t* px = p + static_cast<std::ptrdiff_t>(col) * channels;
      for (int ch = 0; ch < channels; ++ch) px[ch] = value;
    }
  }
}

}  // namespace

void draw_disc(const Circle& c, cv::Mat& out) {
  if (out.empty() || (out.type() != CV_8UC1 && out.type() != CV_8UC3)) {
    std::ostringstream msg;
    msg << "draw_disc: out has type " << cv::typeToString(out.type())
        << ", expected a non-empty CV_8UC1 or CV_8UC3 image";
    throw ConfigError(msg.str());
  }
  clear(out);
  if (!finite_circle(c) || c.radius <= 0) return;
  if (c.elongation > 1.0) {
    draw_ellipse(c, out);
    return;
  }
  const int channels = out.channels();
  const double outer = c.radius + 0.5;
  const double inner = c.radius - 0.5;
  // Pixel bounds are clamped in double before the conversion: a finite but huge circle (a
  // detection far outside the image) must not overflow int (found by fuzz_controller).
  const int row_lo = std::max(0, pixel_index(std::ceil(c.centre.y - outer), out.rows));
  const int row_hi = std::min(out.rows - 1, pixel_index(std::floor(c.centre.y + outer), out.rows));
  for (int row = row_lo; row <= row_hi; ++row) {
    const double dy = row - c.centre.y;
    const double outer_sq = outer * outer - dy * dy;
    if (outer_sq <= 0) continue;
    const double half_outer = std::sqrt(outer_sq);
    // Columns within `half_inner` of the centre are fully covered: no square root needed there.
    const double inner_sq = inner > 0 ? inner * inner - dy * dy : -1.0;
    const double half_inner = inner_sq > 0 ? std::sqrt(inner_sq) : -1.0;
    const int col_lo = std::max(0, pixel_index(std::ceil(c.centre.x - half_outer), out.cols));
    const int col_hi =
        std::min(out.cols - 1, pixel_index(std::floor(c.centre.x + half_outer), out.cols));
    std::uint8_t* p = out.ptr<std::uint8_t>(row);
    for (int col = col_lo; col <= col_hi; ++col) {
      const double dx = col - c.centre.x;
      std::uint8_t v;
      if (std::abs(dx) <= half_inner) {
        v = 255;
      } else {
        v = coverage_byte(outer - std::sqrt(dx * dx + dy * dy));
      }
      if (v == 0) continue;
      std::uint8_t* px = p + static_cast<std::ptrdiff_t>(col) * channels;
      for (int ch = 0; ch < channels; ++ch) px[ch] = v;
    }
  }
}

Detection render_iconic_from_circle(const Circle& circle, cv::Size source,
                                    const IconicConfig& config, cv::Mat& out) {
  prepare(config, out);
  return finish(circle, source, config, out);
}

Detection render_iconic_from_detection(const std::optional<Circle>& circle, cv::Size source,
                                       const IconicConfig& config, cv::Mat& out) {
  prepare(config, out);
  if (!circle) {
    clear(out);
    return Detection{};  // Empty
  }
  return finish(*circle, source, config, out);
}

Detection render_iconic_from_mask(const cv::Mat& mask, const IconicConfig& config, cv::Mat& out,
                                  MaskEncoding encoding) {
  prepare(config, out);
  const std::optional<Circle> circle = circle_from_mask(mask, encoding);  // throws on bad type
  if (!circle) {
    clear(out);
    return Detection{};  // Empty
  }
  return finish(*circle, mask.size(), config, out);
}

Detection render_iconic_from_box(const cv::Rect2d& box, cv::Size source, const IconicConfig& config,
                                 cv::Mat& out) {
  prepare(config, out);
  if (!(std::isfinite(box.x) && std::isfinite(box.y) && std::isfinite(box.width) &&
        std::isfinite(box.height) && box.width >= 0 && box.height >= 0)) {
    clear(out);
    Detection d;
    d.status = DetectionStatus::InvalidInput;
    return d;
  }
  return finish(circle_from_box(box), source, config, out);
}

IconicImage iconic_from_circle(const Circle& circle, cv::Size source, const IconicConfig& config) {
  IconicImage result;
  result.detection = render_iconic_from_circle(circle, source, config, result.image);
  return result;
}

IconicImage iconic_from_mask(const cv::Mat& mask, const IconicConfig& config,
                             MaskEncoding encoding) {
  IconicImage result;
  result.detection = render_iconic_from_mask(mask, config, result.image, encoding);
  return result;
}

IconicImage iconic_from_box(const cv::Rect2d& box, cv::Size source, const IconicConfig& config) {
  IconicImage result;
  result.detection = render_iconic_from_box(box, source, config, result.image);
  return result;
}

}  // namespace seegrasp::vision
