#pragma once
// Runs a Controller on its own thread as camera frames arrive, so that a 1 kHz robot loop can
// read the newest command without ever waiting for the network.
//
//   camera thread:   async.submit(Observation::from_mask(mask), capture_time_s);
//   worker thread:   (inside) tick(newest observation, capture-time difference) -> publish
//   1 kHz loop:      Command c = async.latest();   // wait-free: one atomic load, no lock
//
// Frames that arrive while a tick runs are not queued: the newest replaces the waiting one
// (counted in dropped()), so latency never builds up. Every frame submit() took is accounted
// for: once stop() has returned, frames submitted = frame_ticks() + dropped() (a frame still
// waiting at reset() or stop() counts as dropped). dt is the difference of the capture times
// of the frames ticked (the first frame, and the first after a stale spell, use config.period);
// a capture time that goes backwards is a Fault tick. When no frame arrives for stale_after_s
// seconds (if > 0), the worker ticks without one every period (status Fault, "no camera frame"),
// so the published command ramps to zero with the configured limits; the next frame resumes.
//
// Threading: submit(), reset(), stop() and the statistics may be called from any thread;
// latest() from exactly ONE thread (the real-time loop: it is a single-reader mailbox,
// latest_value.hpp). submit() takes a mutex shared only with the worker, never with latest().
// The thread, the mutex and the mailbox live behind a pointer (pimpl), so this header carries no
// <thread> or <mutex> and their layout can change without breaking programs built against it.
#include <cstdint>
#include <memory>

#include "seegrasp/control/command.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/control/observation.hpp"

namespace seegrasp::control {

class AsyncController {
 public:
  // Takes the controller and starts the worker. Throws std::system_error if the thread cannot
  // be started, Error if `controller` was moved from.
  explicit AsyncController(Controller controller);
  // Stops and joins the worker.
  ~AsyncController();
  AsyncController(const AsyncController&) = delete;
  AsyncController& operator=(const AsyncController&) = delete;

  // Hands over the newest observation and the time its frame was captured (s, a monotonic
  // clock). Does not wait for the tick.
  void submit(Observation observation, double capture_time_s) noexcept;

  // The newest command: sequence 0 and NoTarget before the first tick. Wait-free, allocates
  // nothing. One reader thread only.
  Command latest() noexcept;

  // Asks the worker to reset the controller (Controller::reset) before its next tick; frames
  // submitted before the call are discarded. Returns at once.
  void reset() noexcept;

  // Stops the worker and waits for it (idempotent). latest() keeps returning the last command;
  // submit() does nothing afterwards.
  void stop() noexcept;

  // The controller's configuration (Controller::config(): max_width resolved from the model),
  // e.g. for the CommandFilter. Fixed at construction, so safe to read from any thread.
  const ControllerConfig& config() const noexcept;

  // Ticks run: on a frame, or without one when the camera went stale (stale_ticks()).
  std::uint64_t ticks() const noexcept;
  std::uint64_t stale_ticks() const noexcept;
  std::uint64_t frame_ticks() const noexcept;
  // Frames replaced by a newer one before a tick took them, or discarded by reset() or stop().
  std::uint64_t dropped() const noexcept;
  // Duration of the last tick and the longest one, s (the network's latency as run here).
  double last_tick_s() const noexcept;
  double max_tick_s() const noexcept;

 private:
  struct Impl;
  static Observation no_camera_frame();  // the observation of a stale tick
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::control
