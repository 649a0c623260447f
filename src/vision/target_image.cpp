#include "seegrasp/vision/target_image.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::vision {

void TargetImageConfig::validate() const {
  check::in_range("TargetImageConfig", "radius_fraction", radius_fraction, 1e-6, 0.5);
}

Circle target_circle(int size, const TargetImageConfig& target) {
  target.validate();
  if (size < 1) check::fail("target_circle", "size", size, "an integer >= 1");
  const double centre = 0.5 * (size - 1);
  return Circle{{centre, centre}, target.radius_fraction * size};
}

void render_target_image(const IconicConfig& config, const TargetImageConfig& target,
                         cv::Mat& out) {
  config.validate();
  out.create(config.size, config.size, CV_MAKETYPE(CV_8U, config.channels));
  draw_disc(target_circle(config.size, target), out);
}

cv::Mat target_image(const IconicConfig& config, const TargetImageConfig& target) {
  cv::Mat out;
  render_target_image(config, target, out);
  return out;
}

TargetImageConfig target_for_camera(const TargetImageConfig& reference, double reference_fov_deg,
                                    double fov_deg) {
  constexpr const char* where = "target_for_camera";
  reference.validate();
  for (const auto& [field, value] : {std::pair{"reference_fov_deg", reference_fov_deg},
                                     std::pair{"fov_deg", fov_deg}}) {
    if (!(std::isfinite(value) && value > 0 && value < 180)) {
      check::fail(where, field, value, "degrees in (0, 180)");
    }
  }
  constexpr double kHalfDegToRad = 0.5 * std::numbers::pi / 180.0;
  const TargetImageConfig out{.radius_fraction = reference.radius_fraction *
                                                 std::tan(reference_fov_deg * kHalfDegToRad) /
                                                 std::tan(fov_deg * kHalfDegToRad)};
  if (!(out.radius_fraction > 1e-6 && out.radius_fraction <= 0.5)) {
    std::ostringstream rule;
    rule << "a FOV at which the target disc fits the image (radius fraction " << out.radius_fraction
         << " from " << reference.radius_fraction << " at " << reference_fov_deg
         << " deg; expected <= 0.5)";
    check::fail(where, "fov_deg", fov_deg, rule.str());
  }
  return out;
}

}  // namespace seegrasp::vision
