#include "seegrasp/control/width_streamer.hpp"

#include <cmath>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::control {

void WidthStreamerConfig::validate() const {
  constexpr const char* where = "WidthStreamerConfig";
  check::positive(where, "min_change", min_change);
  check::non_negative(where, "min_interval_s", min_interval_s);
  check::positive(where, "settle_tolerance", settle_tolerance);
  if (!(settle_tolerance < min_change)) {
    check::fail(where, "settle_tolerance", settle_tolerance, "a number < min_change");
  }
  check::non_negative(where, "settle_time_s", settle_time_s);
}

WidthStreamer::WidthStreamer(const WidthStreamerConfig& config) : config_(config) {
  config_.validate();
}

void WidthStreamer::reset() noexcept {
  last_sent_.reset();
  have_steady_ = false;
}

std::optional<double> WidthStreamer::update(double width, double now) noexcept {
  if (!std::isfinite(width) || !std::isfinite(now)) return std::nullopt;
  if (!have_steady_ || std::abs(width - steady_width_) > config_.settle_tolerance) {
    steady_width_ = width;
    steady_since_ = now;
    have_steady_ = true;
  }
  bool send = !last_sent_.has_value();
  if (!send) {
    if (now - sent_at_ < config_.min_interval_s) return std::nullopt;
    const double off = std::abs(width - *last_sent_);
    const bool steady = now - steady_since_ >= config_.settle_time_s;
    send = off >= config_.min_change || (steady && off > config_.settle_tolerance);
  }
  if (!send) return std::nullopt;
  last_sent_ = width;
  sent_at_ = now;
  ++sends_;
  return width;
}

}  // namespace seegrasp::control
