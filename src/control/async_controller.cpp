#include "seegrasp/control/async_controller.hpp"

#include <chrono>
#include <cmath>

namespace seegrasp::control {

AsyncController::AsyncController(Controller controller)
    : controller_(std::move(controller)), worker_([this] { run(); }) {}

AsyncController::~AsyncController() { stop(); }

void AsyncController::submit(Observation observation, double capture_time_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return;
  if (has_pending_) dropped_.fetch_add(1, std::memory_order_relaxed);
  pending_ = std::move(observation);
  pending_time_ = capture_time_s;
  has_pending_ = true;
  wake_.notify_one();
}

void AsyncController::reset() {
  std::lock_guard<std::mutex> lock(mutex_);
  reset_requested_ = true;
  if (has_pending_) dropped_.fetch_add(1, std::memory_order_relaxed);
  has_pending_ = false;
  wake_.notify_one();
}

void AsyncController::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!stopping_ && has_pending_) dropped_.fetch_add(1, std::memory_order_relaxed);
    has_pending_ = false;
    stopping_ = true;
    wake_.notify_one();
  }
  if (worker_.joinable()) worker_.join();
}

void AsyncController::run() {
  using clock = std::chrono::steady_clock;
  const ControllerConfig& config = controller_.config();
  const auto period =
      std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(config.period));
  const auto stale = std::chrono::duration_cast<clock::duration>(
      std::chrono::duration<double>(config.stale_after));
  bool ticked = false;         // a tick has run since the start or the last reset
  bool have_time = false;      // previous_time holds the capture time of the last frame ticked
  double previous_time = 0.0;  // s
  bool starved = false;        // ticking without frames (stale)
  Observation frame;
  for (;;) {
    double frame_time = 0.0;
    bool got_frame = false;
    bool do_reset = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      const auto ready = [&] { return stopping_ || has_pending_ || reset_requested_; };
      if (config.stale_after <= 0.0 || !ticked) {
        wake_.wait(lock, ready);
      } else {
        // Wait stale_after for the next frame; once stale, tick every period.
        wake_.wait_for(lock, starved ? period : stale, ready);
      }
      if (stopping_) return;
      do_reset = reset_requested_;
      reset_requested_ = false;
      if (has_pending_) {
        frame = std::move(pending_);
        pending_ = Observation::none();
        frame_time = pending_time_;
        has_pending_ = false;
        got_frame = true;
      }
    }
    if (do_reset) {
      controller_.reset();
      ticked = have_time = starved = false;
    }
    if (!got_frame && !ticked) continue;

    const auto start = clock::now();
    Command command;
    if (got_frame) {
      // The first frame, and the first after a stale spell, has no usable predecessor.
      const double dt = have_time ? frame_time - previous_time : config.period;
      command = controller_.tick(frame, dt);
      // A capture time that went backwards is a Fault tick; measure the next dt from the newest.
      if (std::isfinite(frame_time)) {
        previous_time = frame_time;
        have_time = true;
      }
      starved = false;
      frame_ticks_.fetch_add(1, std::memory_order_relaxed);
    } else {
      // Stale: tick without a frame so that the published command ramps to zero one period at
      // a time, as smoothly as it would with frames.
      command = controller_.tick(Observation::invalid("no camera frame"), config.period);
      have_time = false;
      starved = true;
      stale_ticks_.fetch_add(1, std::memory_order_relaxed);
    }
    ticked = true;
    mailbox_.publish(command);
    const double took = std::chrono::duration<double>(clock::now() - start).count();
    last_tick_s_.store(took, std::memory_order_relaxed);
    if (took > max_tick_s_.load(std::memory_order_relaxed)) {
      max_tick_s_.store(took, std::memory_order_relaxed);
    }
    ticks_.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace seegrasp::control
