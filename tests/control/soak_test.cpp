// The real-time chain on real threads for a long while: an AsyncController fed by a camera thread
// whose frames come with jittered spacing and long gaps, a network whose latency varies from a
// few ms to more than a camera period, and the 1 kHz CommandFilter reading latest() every step.
//
// Time is simulated so that a million 1 kHz steps take seconds, not 17 minutes: the 1 kHz loop
// advances a shared clock by 1 ms per step, the camera thread submits each frame once the clock
// has passed its capture time, and the network holds its tick until the clock has moved on by
// its latency. Everything else the network thread does (waking up for a frame, drawing it,
// publishing the command) takes no simulated time: the loop holds the clock meanwhile, so the
// latencies are the ones drawn, however the threads are scheduled. The threads still run
// concurrently, so every hand-over (submit, the mailbox, latest()) is exercised as on a robot
// and under ThreadSanitizer (tools/test.sh --tsan).
//
// Checked: no step of the 1 kHz output breaks the speed, acceleration or jerk limit; every width
// is finite and within [0, max_width]; sequence numbers never go back; and every frame the
// camera submitted is accounted for: ticked by the network or counted as dropped.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <cstring>
#include <thread>

#include "fake_policy.hpp"
#include "limit_checker.hpp"
#include "seegrasp/control/async_controller.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/core/rng.hpp"

namespace seegrasp::control {
namespace {

constexpr std::int64_t kSteps = 1'000'000;  // 1 kHz steps: 1000 s of simulated time
constexpr std::int64_t kStepUs = 1000;

// The simulated clock (µs), written by the 1 kHz loop only.
class SimClock {
 public:
  std::int64_t now() const { return us_.load(std::memory_order_acquire); }
  void advance() { us_.fetch_add(kStepUs, std::memory_order_acq_rel); }
  // Waits (yielding) until the clock reaches `t` or `stop` is set; false if stopped.
  bool wait_until(std::int64_t t, const std::atomic<bool>& stop) const {
    while (now() < t) {
      if (stop.load(std::memory_order_acquire)) return false;
      std::this_thread::yield();
    }
    return true;
  }

 private:
  std::atomic<std::int64_t> us_{0};
};

// Where the camera and the network threads are, so that the 1 kHz loop holds the clock while
// either has work due that takes no simulated time.
struct Threads {
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  std::atomic<std::int64_t> camera_next{0};  // µs: the next capture time (kNever once done)
  std::atomic<bool> frame_waiting{false};    // a frame was submitted and no tick has taken it yet
  std::atomic<std::int64_t> latency_until{kNever};  // µs: end of the current network latency
  std::atomic<bool> publishing{false};       // latency over, the command not yet published
  std::atomic<std::uint64_t> published_at{0};  // ticks() once that command is out
  std::atomic<const AsyncController*> async{nullptr};

  bool hold(std::int64_t now) {
    if (now >= camera_next.load(std::memory_order_acquire)) return true;  // a frame is due
    const std::int64_t until = latency_until.load(std::memory_order_acquire);
    if (until != kNever) return now >= until;  // running out its latency: hold once it is over
    if (publishing.load(std::memory_order_acquire)) {
      if (async.load(std::memory_order_acquire)->ticks() < published_at.load()) return true;
      publishing.store(false, std::memory_order_release);
    }
    return frame_waiting.load(std::memory_order_acquire);  // waking up for a frame
  }
};

TEST(Soak, AMillionFilterStepsAgainstAJitteryCameraAndAVaryingNetwork) {
  SimClock clock;
  std::atomic<bool> finished{false};
  std::atomic<std::uint64_t> predictions{0};
  Threads threads;

  // The network: a random field with occasional NaN outputs, 2-70 ms of latency and rare 150 ms
  // stalls (simulated time), on the controller's own thread.
  Rng network_rng(11);
  auto policy = std::make_unique<testing::FakePolicy>(32, 1, [&](const cv::Mat&) {
    predictions.fetch_add(1, std::memory_order_relaxed);
    // This tick's command is out once ticks() has grown by one.
    threads.published_at.store(threads.async.load()->ticks() + 1);
    const double latency_ms = network_rng.uniform() < 0.02 ? 150.0 : network_rng.uniform(2.0, 70.0);
    const std::int64_t until = clock.now() + static_cast<std::int64_t>(latency_ms * 1000.0);
    threads.latency_until.store(until, std::memory_order_release);
    threads.frame_waiting.store(false, std::memory_order_release);
    clock.wait_until(until, finished);
    threads.publishing.store(true, std::memory_order_release);
    threads.latency_until.store(Threads::kNever, std::memory_order_release);
    std::array<float, 4> raw = testing::raw_for(network_rng.uniform(-0.4, 0.4),
                                                network_rng.uniform(-0.4, 0.4),
                                                network_rng.uniform(-0.4, 0.4), network_rng.uniform());
    if (network_rng.uniform() < 0.005) raw[1] = std::nanf("");
    return raw;
  });
  ControllerConfig given;
  given.object_width = 0.05;
  given.stop_speed = 0.0;  // never latch Converged: every frame runs the network
  AsyncController async(Controller(std::move(policy), given));
  threads.async.store(&async);
  const ControllerConfig config = async.config();
  CommandFilter filter(config);

  // The camera: 40 ms +- 8 ms between frames, 1% of the gaps 250-400 ms (longer than
  // stale_after), every frame a detection somewhere in the image.
  std::atomic<std::uint64_t> submitted{0};
  std::thread camera([&] {
    Rng rng(12);
    std::int64_t next_us = 0;
    while (clock.wait_until(next_us, finished)) {
      const cv::Point2d centre(rng.uniform(150.0, 490.0), rng.uniform(120.0, 360.0));
      threads.frame_waiting.store(true, std::memory_order_release);
      async.submit(Observation::from_circle(centre, rng.uniform(20.0, 90.0), {640, 480}),
                   static_cast<double>(next_us) * 1e-6);
      submitted.fetch_add(1, std::memory_order_relaxed);
      const double gap_ms = rng.uniform() < 0.01 ? rng.uniform(250.0, 400.0)
                                                 : rng.uniform(32.0, 48.0);
      next_us += static_cast<std::int64_t>(gap_ms * 1000.0);
      threads.camera_next.store(next_us, std::memory_order_release);
    }
    threads.camera_next.store(Threads::kNever, std::memory_order_release);
  });

  // The 1 kHz loop, with the tool frame turning slowly (a random walk of its rotation).
  testing::LimitChecker check(config.max_speed, config.max_accel, config.max_jerk);
  Rng rng(13);
  Eigen::Matrix3d base_R_camera = Eigen::Matrix3d::Identity();
  std::uint64_t last_sequence = 0, commands_seen = 0, stale_steps = 0, sequence_back = 0;
  std::uint64_t bad_widths = 0, moving_steps = 0, held_too_long = 0;
  for (std::int64_t k = 0; k < kSteps; ++k) {
    // Hold the clock while the camera or the network thread has work due (see Threads); a
    // safety limit of 100 ms of real time keeps a scheduling surprise from stopping the test.
    const auto held_since = std::chrono::steady_clock::now();
    while (threads.hold(clock.now())) {
      if (std::chrono::steady_clock::now() - held_since > std::chrono::milliseconds(100)) {
        ++held_too_long;
        break;
      }
      std::this_thread::yield();
    }
    clock.advance();
    const Command latest = async.latest();
    if (latest.sequence < last_sequence) ++sequence_back;
    if (latest.sequence != last_sequence) ++commands_seen;
    last_sequence = latest.sequence;
    const Eigen::Vector3d turn(rng.normal(), rng.normal(), rng.normal());
    base_R_camera = Eigen::AngleAxisd(2e-4, turn.normalized()).toRotationMatrix() * base_R_camera;
    const FilteredCommand out = filter.update(latest, base_R_camera, 1e-3);
    const std::string problem = check.add(out.base_linear_velocity, 1e-3);
    if (!problem.empty() && check.violations <= 3) ADD_FAILURE() << "step " << k << ": " << problem;
    if (!(std::isfinite(out.gripper_width) && out.gripper_width >= 0.0 &&
          out.gripper_width <= config.max_width)) {
      ++bad_widths;
    }
    if (std::strcmp(out.reason, "stale command") == 0) ++stale_steps;
    if (!out.at_rest) ++moving_steps;
  }
  finished.store(true, std::memory_order_release);
  camera.join();
  async.stop();

  std::printf(
      "[ soak ] %lld filter steps: %llu frames submitted, %llu ticked, %llu dropped; %llu stale "
      "ticks (no frame for stale_after of real time); %llu commands seen at 1 kHz; %llu steps "
      "ramping a stale command; %llu limit violations; peaks speed %.3f, accel %.3f, jerk %.3f "
      "of the limits; clock held over 100 ms %llu times\n",
      static_cast<long long>(kSteps), static_cast<unsigned long long>(submitted.load()),
      static_cast<unsigned long long>(async.frame_ticks()),
      static_cast<unsigned long long>(async.dropped()),
      static_cast<unsigned long long>(async.stale_ticks()),
      static_cast<unsigned long long>(commands_seen), static_cast<unsigned long long>(stale_steps),
      static_cast<unsigned long long>(check.violations), check.max_speed_ratio,
      check.max_accel_ratio, check.max_jerk_ratio,
      static_cast<unsigned long long>(held_too_long));

  EXPECT_EQ(check.samples, static_cast<std::uint64_t>(kSteps));
  EXPECT_EQ(check.violations, 0u);
  EXPECT_EQ(bad_widths, 0u);
  EXPECT_EQ(sequence_back, 0u);
  // Every frame accounted for: ticked or dropped, and each ticked frame ran the network once.
  EXPECT_EQ(submitted.load(), async.frame_ticks() + async.dropped());
  EXPECT_EQ(predictions.load(), async.frame_ticks());
  // The run exercised what it is about: frames arriving faster than the network, camera gaps
  // that made the filter ramp a stale command to zero, and motion near the limits.
  EXPECT_GT(async.dropped(), 0u);
  EXPECT_GT(stale_steps, 0u);
  EXPECT_GT(commands_seen, 1000u);
  EXPECT_GT(moving_steps, static_cast<std::uint64_t>(kSteps / 2));
  EXPECT_GT(check.max_speed_ratio, 0.9);
}

}  // namespace
}  // namespace seegrasp::control
