#include "seegrasp/control/async_controller.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "seegrasp/control/latest_value.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::control {

struct AsyncController::Impl {
  explicit Impl(Controller c) : controller(std::move(c)), config(controller.config()) {}

  void run();

  Controller controller;
  const ControllerConfig config;  // controller.config(), copied so any thread may read it
  LatestValue<Command> mailbox;

  std::mutex mutex;  // guards the fields below it, up to the atomics
  std::condition_variable wake;
  Observation pending;
  double pending_time = 0.0;
  bool has_pending = false;
  bool reset_requested = false;
  bool stopping = false;

  std::atomic<std::uint64_t> ticks{0};
  std::atomic<std::uint64_t> dropped{0};
  std::atomic<std::uint64_t> stale_ticks{0};
  std::atomic<std::uint64_t> frame_ticks{0};
  std::atomic<double> last_tick_s{0.0};
  std::atomic<double> max_tick_s{0.0};
  std::thread worker;  // last: started after everything above exists
};

Observation AsyncController::no_camera_frame() { return Observation::invalid("no camera frame"); }

AsyncController::AsyncController(Controller controller)
    : impl_(std::make_unique<Impl>(std::move(controller))) {
  impl_->worker = std::thread([impl = impl_.get()] { impl->run(); });
}

AsyncController::~AsyncController() { stop(); }

void AsyncController::submit(Observation observation, double capture_time_s) noexcept {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mutex);
  if (m.stopping) return;
  if (m.has_pending) m.dropped.fetch_add(1, std::memory_order_relaxed);
  m.pending = std::move(observation);
  m.pending_time = capture_time_s;
  m.has_pending = true;
  m.wake.notify_one();
}

Command AsyncController::latest() noexcept { return impl_->mailbox.read(); }

void AsyncController::reset() noexcept {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mutex);
  m.reset_requested = true;
  if (m.has_pending) m.dropped.fetch_add(1, std::memory_order_relaxed);
  m.has_pending = false;
  m.wake.notify_one();
}

void AsyncController::stop() noexcept {
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    if (!m.stopping && m.has_pending) m.dropped.fetch_add(1, std::memory_order_relaxed);
    m.has_pending = false;
    m.stopping = true;
    m.wake.notify_one();
  }
  if (m.worker.joinable()) m.worker.join();
}

const ControllerConfig& AsyncController::config() const noexcept { return impl_->config; }
std::uint64_t AsyncController::ticks() const noexcept {
  return impl_->ticks.load(std::memory_order_relaxed);
}
std::uint64_t AsyncController::stale_ticks() const noexcept {
  return impl_->stale_ticks.load(std::memory_order_relaxed);
}
std::uint64_t AsyncController::frame_ticks() const noexcept {
  return impl_->frame_ticks.load(std::memory_order_relaxed);
}
std::uint64_t AsyncController::dropped() const noexcept {
  return impl_->dropped.load(std::memory_order_relaxed);
}
double AsyncController::last_tick_s() const noexcept {
  return impl_->last_tick_s.load(std::memory_order_relaxed);
}
double AsyncController::max_tick_s() const noexcept {
  return impl_->max_tick_s.load(std::memory_order_relaxed);
}

void AsyncController::Impl::run() {
  using clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(config.period_s));
  const auto stale = std::chrono::duration_cast<clock::duration>(
      std::chrono::duration<double>(config.stale_after_s));
  const Observation stale_frame = AsyncController::no_camera_frame();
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
      std::unique_lock<std::mutex> lock(mutex);
      const auto ready = [&] { return stopping || has_pending || reset_requested; };
      if (config.stale_after_s <= 0.0 || !ticked) {
        wake.wait(lock, ready);
      } else {
        // Wait stale_after_s for the next frame; once stale, tick every period.
        wake.wait_for(lock, starved ? period : stale, ready);
      }
      if (stopping) return;
      do_reset = reset_requested;
      reset_requested = false;
      if (has_pending) {
        frame = std::move(pending);
        pending = Observation::none();
        frame_time = pending_time;
        has_pending = false;
        got_frame = true;
      }
    }
    if (do_reset) {
      controller.reset();
      ticked = have_time = starved = false;
    }
    if (!got_frame && !ticked) continue;

    const auto start = clock::now();
    Command command;
    if (got_frame) {
      // The first frame, and the first after a stale spell, has no usable predecessor.
      const double dt = have_time ? frame_time - previous_time : config.period_s;
      command = controller.tick(frame, dt);
      // A capture time that went backwards is a Fault tick; measure the next dt from the newest.
      if (std::isfinite(frame_time)) {
        previous_time = frame_time;
        have_time = true;
      }
      starved = false;
      frame_ticks.fetch_add(1, std::memory_order_relaxed);
    } else {
      // Stale: tick without a frame so that the published command ramps to zero one period at
      // a time, as smoothly as it would with frames.
      command = controller.tick(stale_frame, config.period_s);
      have_time = false;
      starved = true;
      stale_ticks.fetch_add(1, std::memory_order_relaxed);
    }
    ticked = true;
    mailbox.publish(command);
    const double took = std::chrono::duration<double>(clock::now() - start).count();
    last_tick_s.store(took, std::memory_order_relaxed);
    if (took > max_tick_s.load(std::memory_order_relaxed)) {
      max_tick_s.store(took, std::memory_order_relaxed);
    }
    ticks.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace seegrasp::control
