// "The tick allocates nothing after the first call", measured with the suite's allocation tracker
// (tests/support/allocation_tracker.hpp), which sees malloc and operator new in every library
// (OpenCV's cv::Mat and Eigen's dynamic matrices allocate through malloc, not operator new).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "allocation_tracker.hpp"
#include "fake_policy.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/control/latest_value.hpp"
#include "seegrasp/control/width_streamer.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::control {
namespace {

using testing::FakePolicy;
using testing::raw_for;

// Counts the allocations made by `f` (in any thread).
template <typename F>
long allocations_in(F&& f) {
  const seegrasp::test::AllocationScope scope;
  f();
  return static_cast<long>(scope.count());
}

TEST(Allocation, TheCounterSeesAllocations) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "thread sanitizer build";
  EXPECT_GE(allocations_in([] {
              int* volatile p = new int(3);  // volatile: the pair cannot be optimised away
              delete p;
            }),
            1);
  EXPECT_GE(allocations_in([] { cv::Mat m(10, 10, CV_8UC1); }), 1);
}

// Every observation kind and every status, in a fixed mix.
std::vector<Observation> mixed_observations(int size) {
  cv::Mat empty = cv::Mat::zeros(48, 64, CV_8UC1);
  cv::Mat blob = empty.clone();
  cv::circle(blob, {30, 20}, 8, cv::Scalar(255), cv::FILLED);
  const cv::Size image(640, 480);
  return {Observation::from_circle({320, 240}, 60, image),
          Observation::from_box({100, 80, 120, 90}, image),
          Observation::from_mask(blob),
          Observation::from_mask(empty),
          Observation::none(),
          Observation::from_circle({-900, 240}, 20, image),
          Observation::from_circle({320, 240}, std::nan(""), image),
          Observation::from_iconic(cv::Mat(size, size, CV_8UC1, cv::Scalar(255))),
          Observation::from_iconic(cv::Mat(size, size, CV_8UC3, cv::Scalar(255, 255, 255))),
          Observation::from_iconic(cv::Mat(size, size, CV_32FC1, cv::Scalar(std::nan("")))),
          Observation::from_iconic(cv::Mat::zeros(size + 3, size, CV_8UC1))};
}

void run_mix(Controller& controller, const std::vector<Observation>& observations, int ticks,
             std::uint64_t seed) {
  Rng rng(seed);
  for (int k = 0; k < ticks; ++k) {
    const double u = rng.uniform();
    const double dt = u < 0.05 ? -1.0 : (u < 0.1 ? std::nan("") : 0.04 * rng.uniform(0.5, 1.5));
    controller.tick(observations[rng.below(observations.size())], dt);
    if (controller.converged() && rng.uniform() < 0.1) controller.reset();
  }
}

TEST(Allocation, TickAllocatesNothingAfterTheFirstCall) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "thread sanitizer build";
  std::array<float, 4> output = raw_for(0.1, 0, 0, 0.5);
  Rng outputs(5);
  auto policy = std::make_unique<FakePolicy>(48, 3, [&](const cv::Mat&) {
    const double u = outputs.uniform();
    output = raw_for(0.2 * (u - 0.5), 0.01, 0, u);  // some below stop_speed: Converged
    if (u < 0.05) output[0] = std::nanf("");
    return output;
  });
  Controller controller(std::move(policy));
  const std::vector<Observation> observations = mixed_observations(48);
  for (const Observation& o : observations) controller.tick(o, 0.04);  // warm-up
  const long n = allocations_in([&] { run_mix(controller, observations, 5000, 11); });
  EXPECT_EQ(n, 0) << "allocations in 5000 ticks";
}

nn::Model tiny_model() {
  const nn::Architecture tiny{.input_size = 64,
                              .pixel_format = nn::PixelFormat::Gray,
                              .width_multiplier = 0.05,
                              .head_hidden = {16},
                              .dropout = 0.0};
  nn::Model model = nn::Model::random(tiny, 3);
  model.label_normalization = testing::test_normalization();
  model.setup = nn::ModelSetup{};
  return model;
}

// The whole contract with the real network (nn's InferenceSession promises an allocation-free
// predict()), with one inference thread (the default; nn then runs no OpenMP region, whose
// one-thread teams libgomp re-allocates) and with two.
TEST(Allocation, NetworkTickAllocatesNothingAfterTheFirstCall) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "thread sanitizer build";
  for (int threads : {1, 2}) {
    Controller controller = Controller::from_model(
        tiny_model(), ControllerConfig{.inference_threads = threads}, "tiny");
    const std::vector<Observation> observations = mixed_observations(64);
    for (const Observation& o : observations) controller.tick(o, 0.04);
    const long n = allocations_in([&] { run_mix(controller, observations, 200, 12); });
    EXPECT_EQ(n, 0) << "allocations in 200 network ticks with " << threads << " threads";
  }
}

// The controller's own share: a tick on a detection allocates no more than the session's
// predict() alone does on the same image.
TEST(Allocation, NetworkTickAddsNoAllocationToTheInferenceSession) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "thread sanitizer build";
  const nn::Model model = tiny_model();
  nn::InferenceSession session(model, nn::InferenceOptions{.threads = 1});
  Controller controller = Controller::from_model(tiny_model(), ControllerConfig{}, "tiny");
  const Observation detection = Observation::from_circle({320, 240}, 60, {640, 480});
  controller.tick(detection, 0.04);
  const cv::Mat image = controller.last_input().clone();
  const nn::ImageView view{image.data, image.rows, image.cols, 1,
                           static_cast<std::ptrdiff_t>(image.step)};
  session.set_target(view);
  session.predict(view);
  const long by_session = allocations_in([&] {
    for (int i = 0; i < 100; ++i) session.predict(view);
  });
  const long by_ticks = allocations_in([&] {
    for (int i = 0; i < 100; ++i) controller.tick(detection, 0.04);
  });
  EXPECT_EQ(by_session, 0) << "allocations in 100 predict() calls with 1 thread";
  EXPECT_EQ(by_ticks, by_session) << "the session alone made " << by_session;
}

TEST(Allocation, ObservationsFromDetectionsAllocateNothing) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "thread sanitizer build";
  cv::Mat mask = cv::Mat::zeros(48, 64, CV_8UC1);
  cv::circle(mask, {30, 20}, 8, cv::Scalar(255), cv::FILLED);
  long n = allocations_in([&] {
    for (int i = 0; i < 100; ++i) {
      Observation a = Observation::from_circle({320, 240}, 60, {640, 480});
      Observation b = Observation::from_box({1, 2, 30, 40}, {640, 480});
      Observation c = Observation::from_mask(mask);
      Observation d = Observation::none();
      (void)a, (void)b, (void)c, (void)d;
    }
  });
  EXPECT_EQ(n, 0);
}

TEST(Allocation, FilterMailboxAndStreamerAllocateNothing) {
  if (!seegrasp::test::allocation_tracking_available()) GTEST_SKIP() << "thread sanitizer build";
  CommandFilter filter(ControllerConfig{.max_width = 0.08});
  LatestValue<Command> mailbox;
  WidthStreamer streamer;
  Command c;
  c.status = Status::Approaching;
  const long n = allocations_in([&] {
    for (int i = 0; i < 20000; ++i) {
      if (i % 40 == 0) {
        c.sequence++;
        c.camera_linear_velocity = Eigen::Vector3d(0.1 * std::sin(i * 1e-3), 0.05, 0);
        c.gripper_width = 0.08 - 1e-6 * i;
        mailbox.publish(c);
      }
      const FilteredCommand out = filter.update(mailbox.read(), Eigen::Matrix3d::Identity(), 1e-3);
      streamer.update(out.gripper_width, i * 1e-3);
    }
  });
  EXPECT_EQ(n, 0);
}

}  // namespace
}  // namespace seegrasp::control
