#include "seegrasp/control/async_controller.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "fake_policy.hpp"
#include "seegrasp/control/latest_value.hpp"

namespace seegrasp::control {
namespace {

using namespace std::chrono_literals;
using testing::FakePolicy;
using testing::raw_for;

// A value whose fields must always agree: a torn read would mix two of them.
struct Triple {
  long a = 0, b = 0, c = 0;
};

TEST(LatestValue, TheReaderSeesWholeValuesNeverGoingBack) {
  LatestValue<Triple> box;
  std::atomic<bool> done{false};
  std::atomic<long> reads{0};
  long last = 0, torn = 0, backwards = 0;
  std::thread reader([&] {
    while (!done.load(std::memory_order_acquire)) {
      const Triple& t = box.read();
      if (t.b != 2 * t.a || t.c != 3 * t.a) ++torn;
      if (t.a < last) ++backwards;
      last = t.a;
      reads.fetch_add(1, std::memory_order_relaxed);
    }
  });
  // Publish until both sides have done plenty, however the two threads get scheduled.
  long i = 0;
  while (i < 300000 || reads.load(std::memory_order_relaxed) < 100000) {
    ++i;
    box.publish(Triple{i, 2 * i, 3 * i});
  }
  done.store(true, std::memory_order_release);
  reader.join();
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(backwards, 0);
  EXPECT_EQ(box.read().a, i);  // the last value is never lost
}

struct AsyncRig {
  std::atomic<int> predictions{0};
  std::atomic<int> sleep_ms{0};
  Controller make(const ControllerConfig& config = {}) {
    return Controller(
        std::make_unique<FakePolicy>(32, 1,
                                     [this](const cv::Mat&) {
                                       ++predictions;
                                       if (int ms = sleep_ms.load()) {
                                         std::this_thread::sleep_for(std::chrono::milliseconds(ms));
                                       }
                                       return raw_for(0.1, 0, 0, 0.5);
                                     }),
        config);
  }
};

Observation detection() { return Observation::from_circle({320, 240}, 60, {640, 480}); }

// Polls until `done` or 5 s.
template <typename F>
bool eventually(F&& done) {
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

TEST(AsyncController, PublishesATickPerFrame) {
  AsyncRig rig;
  AsyncController async(rig.make(ControllerConfig{.stale_after_s = 0}));
  EXPECT_EQ(async.latest().sequence, 0u);
  EXPECT_EQ(async.latest().status, Status::NoTarget);
  for (int i = 0; i < 5; ++i) {
    async.submit(detection(), 0.04 * i);
    ASSERT_TRUE(eventually([&] { return async.ticks() == static_cast<std::uint64_t>(i + 1); }));
  }
  const Command c = async.latest();
  EXPECT_EQ(c.sequence, 5u);
  EXPECT_EQ(c.status, Status::Approaching);
  EXPECT_GT(c.camera_linear_velocity.x(), 0.0);
  EXPECT_GT(async.max_tick_s(), 0.0);
}

TEST(AsyncController, DropsFramesThatArriveDuringATickInsteadOfQueueingThem) {
  AsyncRig rig;
  rig.sleep_ms = 30;
  AsyncController async(rig.make(ControllerConfig{.stale_after_s = 0}));
  for (int i = 0; i < 20; ++i) {
    async.submit(detection(), 0.005 * i);
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(eventually([&] { return async.ticks() + async.dropped() == 20; }));
  EXPECT_GT(async.dropped(), 0u);
  EXPECT_LT(async.ticks(), 20u);
}

TEST(AsyncController, TicksWithoutFramesWhenStaleAndResumes) {
  AsyncRig rig;
  AsyncController async(rig.make(ControllerConfig{.stale_after_s = 0.05, .period_s = 0.01}));
  for (int i = 0; i < 10; ++i) {
    async.submit(detection(), 0.01 * i);
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_TRUE(eventually([&] { return async.latest().status == Status::Fault; }));
  EXPECT_STREQ(async.latest().reason, "no camera frame");
  ASSERT_TRUE(eventually([&] { return async.latest().camera_linear_velocity.isZero(0.0); }));
  async.submit(detection(), 10.0);
  ASSERT_TRUE(eventually([&] { return async.latest().status == Status::Approaching; }));
}

// The yaw rate travels with the rest of the command: published, limited, and ramped to zero
// with the linear velocity when the camera goes stale.
TEST(AsyncController, PublishesTheYawRateAndRampsItToZeroWhenStale) {
  auto policy = std::make_unique<FakePolicy>(32, 1, [](const cv::Mat&) {
    return raw_for(0.0, 0, 0, 0.5);
  });
  policy->yaw = [] { return 0.5; };  // rad/s, within max_yaw_rate
  const ControllerConfig config{.stale_after_s = 0.05, .period_s = 0.01};
  AsyncController async(Controller(std::move(policy), config));
  for (int i = 0; i < 40; ++i) {
    async.submit(detection(), 0.01 * i);
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_TRUE(eventually([&] { return async.frame_ticks() >= 10; }));
  const Command turning = async.latest();
  EXPECT_GT(turning.camera_yaw_rate, 0.0);
  EXPECT_LE(turning.camera_yaw_rate, config.max_yaw_rate);
  ASSERT_TRUE(eventually([&] { return async.latest().status == Status::Fault; }));
  ASSERT_TRUE(eventually([&] { return async.latest().camera_yaw_rate == 0.0; }))
      << "a stale camera ramps the turn to zero too";
}

TEST(AsyncController, ResetAndStop) {
  AsyncRig rig;
  AsyncController async(rig.make(ControllerConfig{.stale_after_s = 0}));
  async.submit(detection(), 0.0);
  ASSERT_TRUE(eventually([&] { return async.ticks() == 1; }));
  async.reset();
  async.submit(detection(), 0.04);
  ASSERT_TRUE(eventually([&] { return async.ticks() == 2; }));
  async.stop();
  async.stop();
  async.submit(detection(), 0.08);
  std::this_thread::sleep_for(20ms);
  EXPECT_EQ(async.ticks(), 2u);
  EXPECT_EQ(async.latest().sequence, 2u);
}

}  // namespace
}  // namespace seegrasp::control
