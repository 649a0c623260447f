#pragma once
// Streams a continuous width command to a gripper whose API blocks (Franka's
// franka::Gripper::move(width, speed) returns only when the fingers stop). The paper's synergy
// closes the gripper *while* the arm approaches, so the width changes every 25 Hz tick; sending
// every tick would queue up blocking moves and fall further and further behind.
//
// The streamer decides when a new target is worth a move():
//   - the first width is always sent;
//   - then a width is sent when it differs from the last one sent by at least min_change
//     (hysteresis: noise in the network's width output does not make the fingers chatter),
//   - or, so that the final width is reached exactly, when it differs by more than
//     settle_tolerance and has stayed within settle_tolerance of itself for settle_time_s;
//   - never twice within min_interval_s (a bounded send rate).
// Between sends the fingers move at the speed passed to move() (use max_width_speed), so each
// move of min_change blocks for about min_change / speed (50 ms with the defaults).
//
// Usage, in the gripper's own thread (not the 1 kHz loop, since move() blocks):
//   WidthStreamer streamer;
//   while (running) {
//     if (auto w = streamer.update(async.latest().gripper_width, seconds_now())) {
//       gripper.move(*w, config.max_width_speed);
//     } else {
//       sleep_for(5ms);
//     }
//   }
//
// Threading: not thread-safe; one streamer per gripper thread. Allocates nothing.
#include <cstdint>
#include <optional>

namespace seegrasp::control {

struct WidthStreamerConfig {
  double min_change = 0.005;         // m, > 0: hysteresis
  double min_interval_s = 0.05;      // s, >= 0: at most one send per interval
  double settle_tolerance = 0.0005;  // m, > 0 and < min_change
  double settle_time_s = 0.2;        // s, >= 0: steadiness before a small final correction
  // Throws ConfigError naming the field.
  void validate() const;
};

class WidthStreamer {
 public:
  // Throws ConfigError if `config` does not validate.
  explicit WidthStreamer(const WidthStreamerConfig& config = {});

  // `width`: the commanded width now (m). `now`: a monotonic clock (s). Returns the width to send
  // now, or nothing. Non-finite inputs are ignored (nothing is sent).
  std::optional<double> update(double width, double now) noexcept;

  // Forgets what was sent: the next update sends.
  void reset() noexcept;

  std::optional<double> last_sent() const { return last_sent_; }
  std::uint64_t sends() const { return sends_; }
  const WidthStreamerConfig& config() const { return config_; }

 private:
  WidthStreamerConfig config_;
  std::optional<double> last_sent_;
  double sent_at_ = 0.0;       // s
  double steady_width_ = 0.0;  // m, the width the command has stayed near
  double steady_since_ = 0.0;  // s
  bool have_steady_ = false;
  std::uint64_t sends_ = 0;
};

}  // namespace seegrasp::control
