#include "seegrasp/vision/target_image.hpp"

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

}  // namespace seegrasp::vision
