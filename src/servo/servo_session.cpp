#include "seegrasp/servo/servo_session.hpp"

#include <cmath>

#include "seegrasp/core/error.hpp"

namespace seegrasp::servo {

ServoSession::ServoSession(control::Controller controller,
                           std::unique_ptr<vision::Detector> detector)
    : controller_(std::move(controller)), detector_(std::move(detector)) {
  if (!detector_) throw ConfigError("ServoSession: the detector is null");
}

ServoFrame ServoSession::process(const cv::Mat& image, double dt, vision::ChannelOrder order) {
  ServoFrame f;
  f.index = frames_++;
  if (f.index > 0 && std::isfinite(dt)) time_ += dt;
  f.time_s = time_;
  const vision::DetectorResult d = detector_->detect({.image = image, .order = order});
  f.kind = d.kind;
  f.detection_reason = d.reason;
  f.box = d.box;
  f.score = d.score;
  f.class_id = d.class_id;
  f.circle = d.circle();
  if (d.kind == vision::DetectionKind::Mask) f.mask = d.mask.clone();
  last_ = f.circle
              ? control::Observation::from_circle(f.circle->centre, f.circle->radius, image.size())
              : control::Observation::none();
  f.command = controller_.tick(last_, dt);
  f.input = controller_.last_input().clone();
  return f;
}

void ServoSession::settle(ServoFrame& frame, int max_ticks) {
  const double period = controller_.config().period_s;
  control::Command previous = frame.command, now = frame.command;
  int ticks = 0;
  while (ticks < max_ticks) {
    now = controller_.tick(last_, period);
    ++ticks;
    const bool still = (now.camera_linear_velocity - previous.camera_linear_velocity).norm() < 1e-6 &&
                       std::abs(now.gripper_width - previous.gripper_width) < 1e-7 &&
                       now.status == previous.status;
    previous = now;
    if (still) break;
  }
  frame.steady = now;
  frame.settle_ticks = ticks;
}

void ServoSession::reset() {
  controller_.reset();
  detector_->reset();
  last_ = control::Observation::none();
  frames_ = 0;
  time_ = 0.0;
}

}  // namespace seegrasp::servo
