#include "seegrasp/expert/detection_noise.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::expert {

DetectionNoiseConfig DetectionNoiseConfig::none() {
  DetectionNoiseConfig c;
  c.jitter_probability = 0.0;
  c.occlusion_probability = 0.0;
  c.box_probability = 0.0;
  return c;
}

bool DetectionNoiseConfig::any() const {
  return jitter_probability > 0 || occlusion_probability > 0 || box_probability > 0;
}

void DetectionNoiseConfig::validate() const {
  constexpr const char* where = "DetectionNoiseConfig";
  check::in_range(where, "jitter_probability", jitter_probability, 0.0, 1.0);
  check::in_range(where, "jitter_centre", jitter_centre, 0.0, 0.1);
  check::in_range(where, "jitter_radius", jitter_radius, 0.0, 0.2);
  check::in_range(where, "occlusion_probability", occlusion_probability, 0.0, 1.0);
  if (!(std::isfinite(occlusion_max_fraction) && occlusion_max_fraction >= 0 &&
        occlusion_max_fraction < 1)) {
    check::fail(where, "occlusion_max_fraction", occlusion_max_fraction, "a fraction in [0, 1)");
  }
  check::in_range(where, "box_probability", box_probability, 0.0, 1.0);
  check::in_range(where, "box_jitter", box_jitter, 0.0, 0.1);
}

namespace {

// A standard normal cut at 3 sigma: a rare 5-sigma draw must not turn a jitter into a jump.
double bounded_normal(Rng& rng) { return std::clamp(rng.normal(), -3.0, 3.0); }

// Clears the mask rows whose centres lie above y_cut (top = true) or below it, in the pixel-centre
// convention of vision/circle.hpp (row j spans [j - 0.5, j + 0.5]).
void clear_rows(cv::Mat& mask, double y_cut, bool top) {
  const int rows = mask.rows;
  int begin = 0, end = 0;  // [begin, end)
  if (top) {
    end = std::clamp(static_cast<int>(std::floor(y_cut)) + 1, 0, rows);
    if (end > 0 && static_cast<double>(end - 1) >= y_cut) --end;  // row centre exactly on the cut
  } else {
    begin = std::clamp(static_cast<int>(std::floor(y_cut)) + 1, 0, rows);
    end = rows;
  }
  for (int j = begin; j < end; ++j) std::memset(mask.ptr(j), 0, static_cast<std::size_t>(mask.cols));
}

}  // namespace

vision::Detection render_detection(const sim::PinholeCamera& camera,
                                   const Eigen::Vector3d& camera_p_ball, double radius,
                                   const DetectionNoiseConfig& noise, Rng& rng,
                                   const vision::IconicConfig& image, cv::Mat& mask, cv::Mat& out,
                                   AppliedNoise* applied) {
  noise.validate();
  if (!camera_p_ball.allFinite()) {
    throw ConfigError("render_detection: camera_p_ball is not finite: expected metres");
  }
  check::positive("render_detection", "radius", radius);
  AppliedNoise a;
  Eigen::Vector3d centre = camera_p_ball;
  double r = radius;
  const double side = camera.resolution();
  if (noise.jitter_probability > 0 && rng.uniform() < noise.jitter_probability) {
    a.jitter = true;
    // A shift of s px at depth z is s z / f across the view; the ball keeps its depth.
    const double sx = bounded_normal(rng) * noise.jitter_centre * side;
    const double sy = bounded_normal(rng) * noise.jitter_centre * side;
    if (centre.z() > 0) {
      centre.x() += sx * centre.z() / camera.focal_px();
      centre.y() += sy * centre.z() / camera.focal_px();
    }
    r *= std::max(0.5, 1.0 + bounded_normal(rng) * noise.jitter_radius);
  }
  bool occlude_top = false;
  double occluded = 0.0;  // fraction of the silhouette's height
  if (noise.occlusion_probability > 0 && rng.uniform() < noise.occlusion_probability) {
    a.occlusion = true;
    occlude_top = rng.uniform() < 0.5;
    occluded = rng.uniform(0.0, noise.occlusion_max_fraction);
  }
  if (noise.box_probability > 0 && rng.uniform() < noise.box_probability) a.box = true;

  vision::Detection detection;
  if (a.box) {
    const sim::SphereProjection p = sim::project_sphere(camera, centre, r);
    if (p.kind == sim::SilhouetteKind::Ellipse) {
      // The detector's box around the visible part of the silhouette, each edge off a little.
      double x0 = p.bounds.x, x1 = p.bounds.x + p.bounds.width;
      double y0 = p.bounds.y, y1 = p.bounds.y + p.bounds.height;
      if (a.occlusion) {
        const double cut = occluded * (y1 - y0);
        if (occlude_top) y0 += cut; else y1 -= cut;
      }
      const double s = noise.box_jitter * side;
      x0 += bounded_normal(rng) * s;
      x1 += bounded_normal(rng) * s;
      y0 += bounded_normal(rng) * s;
      y1 += bounded_normal(rng) * s;
      const cv::Rect2d box(std::min(x0, x1), std::min(y0, y1), std::abs(x1 - x0), std::abs(y1 - y0));
      detection = vision::render_iconic_from_box(box, camera.image_size(), image, out);
      if (applied != nullptr) *applied = a;
      return detection;
    }
    a.box = false;  // no bounded silhouette, no box: fall back to the mask
  }
  const sim::SphereProjection p = sim::render_sphere_mask(camera, centre, r, mask);
  if (a.occlusion) {
    if (p.kind == sim::SilhouetteKind::Ellipse) {
      const double y0 = p.bounds.y, y1 = p.bounds.y + p.bounds.height;
      const double cut = occluded * (y1 - y0);
      clear_rows(mask, occlude_top ? y0 + cut : y1 - cut, occlude_top);
    } else {
      a.occlusion = false;
    }
  }
  detection = vision::render_iconic_from_mask(mask, image, out);
  if (applied != nullptr) *applied = a;
  return detection;
}

}  // namespace seegrasp::expert
