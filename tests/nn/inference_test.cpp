// The control tick allocates nothing after construction: every allocation in the process is
// counted (tests/support/allocation_tracker.hpp: malloc, so OpenMP's, Eigen's and operator new's).
#include <errno.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "allocation_tracker.hpp"
#include "reference.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/training_session.hpp"

namespace seegrasp::nn {
namespace {

Architecture small(PixelFormat format) {
  return Architecture{.input_size = 72,
                      .pixel_format = format,
                      .width_multiplier = 0.25,
                      .head_hidden = {64, 32, 16},
                      .dropout = 0.5};
}

TEST(InferenceSession, TickAllocatesNothingAfterConstruction) {
  for (const auto precision : {HeadPrecision::F32, HeadPrecision::Bf16, HeadPrecision::Int8}) {
    const Model model = Model::random(small(PixelFormat::Rgb), 1);
    const auto a = reference::random_image(72, 3, 2), b = reference::random_image(72, 3, 3);
    const ImageView current{a.data(), 72, 72, 3}, target{b.data(), 72, 72, 3};
    InferenceSession session(model, {.threads = 2, .head_precision = precision});
    if (!test::allocation_tracking_available()) GTEST_SKIP() << "thread sanitizer build";
    // Counting works: this allocation is seen.
    {
      const test::AllocationScope probe_scope;
      std::vector<int>* volatile probe = new std::vector<int>(10);
      delete probe;
      ASSERT_GT(probe_scope.count(), 0u);
    }

    const test::AllocationScope scope;
    session.set_target(target);
    RawOutput y{};
    for (int i = 0; i < 20; ++i) y = session.predict(i % 2 ? current : target);
    (void)session.predict_pair(current, target);
    EXPECT_EQ(scope.count(), 0u);
    EXPECT_TRUE(std::isfinite(y[0]));
  }
}

// A narrower head's tick against the float32 one on the same random model: close (within
// `relative` of the outputs' scale) but not equal (the narrow path is really taken), and
// predict_pair stays float32 whatever the head's precision.
void expect_head_close_to_float32(PixelFormat format, std::uint64_t seed, int threads,
                                  HeadPrecision precision, double relative) {
  const Model model = Model::random(small(format), seed);
  const int c = format == PixelFormat::Rgb ? 3 : 1;
  const auto a = reference::random_image(72, c, seed + 1);
  const auto b = reference::random_image(72, c, seed + 2);
  const ImageView current{a.data(), 72, 72, c}, target{b.data(), 72, 72, c};
  InferenceSession f32(model, {.threads = threads});
  InferenceSession narrow(model, {.threads = threads, .head_precision = precision});
  f32.set_target(target);
  narrow.set_target(target);
  const RawOutput x = f32.predict(current), y = narrow.predict(current);
  double scale = 0;
  for (int k = 0; k < 4; ++k) scale = std::max(scale, double(std::abs(x[k])));
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(x[k], y[k], relative * scale);
  EXPECT_NE(x, y);
  EXPECT_EQ(narrow.predict_pair(current, target), f32.predict_pair(current, target));
}

TEST(InferenceSession, Bf16HeadStaysCloseToFloat32) {
  // 8 mantissa bits in the weights.
  expect_head_close_to_float32(PixelFormat::Gray, 4, 1, HeadPrecision::Bf16, 2e-2);
}

TEST(InferenceSession, Int8HeadStaysCloseToFloat32) {
  // 255 levels per weight row.
  expect_head_close_to_float32(PixelFormat::Rgb, 15, 2, HeadPrecision::Int8, 3e-2);
}

TEST(HeadPrecision, NamesRoundTripAndUnknownNamesAreRefused) {
  for (const auto p : {HeadPrecision::F32, HeadPrecision::Bf16, HeadPrecision::Int8}) {
    EXPECT_EQ(parse_head_precision(head_precision_name(p), "x"), p);
  }
  try {
    parse_head_precision("fp16", "ControllerConfig.head_precision");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "ControllerConfig.head_precision = \"fp16\": expected f32, bf16 or int8");
  }
}

TEST(InferenceSession, RefusesImagesOfTheWrongSizeOrFormat) {
  const Model model = Model::random(small(PixelFormat::Gray), 7);
  InferenceSession session(model, {.threads = 1});
  const auto rgb = reference::random_image(72, 3, 8), big = reference::random_image(80, 1, 9);
  try {
    session.set_target({rgb.data(), 72, 72, 3}, "target.png");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "target.png: image is 72x72 with 3 channels, expected 72x72 with 1 channel (gray, "
              "8-bit)");
  }
  EXPECT_THROW(session.set_target({big.data(), 80, 80, 1}), ConfigError);
  EXPECT_FALSE(session.has_target());
}

TEST(InferenceSession, ModelWithoutInputSizeNeedsOne) {
  Model model = Model::random(small(PixelFormat::Gray), 10);
  model.architecture.input_size = 0;
  EXPECT_THROW(InferenceSession(model, {.threads = 1}), ConfigError);
  InferenceSession session(model, {.threads = 1, .input_size = 64});
  EXPECT_EQ(session.input_size(), 64);
}

TEST(InferenceSession, RowStrideIsHonoured) {
  const Model model = Model::random(small(PixelFormat::Rgb), 11);
  const auto a = reference::random_image(72, 3, 12), b = reference::random_image(72, 3, 13);
  // The same current image with 5 bytes of padding per row.
  std::vector<std::uint8_t> padded(72 * (72 * 3 + 5), 77);
  for (int y = 0; y < 72; ++y) std::copy_n(a.data() + y * 216, 216, padded.data() + y * 221);
  InferenceSession session(model, {.threads = 2});
  session.set_target({b.data(), 72, 72, 3});
  EXPECT_EQ(session.predict({a.data(), 72, 72, 3}),
            session.predict({padded.data(), 72, 72, 3, 221}));
}

TEST(TrainingSession, SteadyStateStepAllocatesNothing) {
  if (!test::allocation_tracking_available()) GTEST_SKIP() << "thread sanitizer build";
  const Architecture arch = small(PixelFormat::Gray);
  const Model model = Model::random(arch, 14);
  std::vector<std::vector<std::uint8_t>> data;
  std::vector<ImageView> current;
  for (int i = 0; i < 6; ++i) data.push_back(reference::random_image(72, 1, 20 + i));
  for (auto& d : data) current.push_back({d.data(), 72, 72, 1});
  const ImageView target[1] = {current[0]};
  const std::vector<std::array<float, 4>> labels(6, {0.5f, 0.5f, 0.5f, 0.5f});
  for (const TrainingPrecision precision : {TrainingPrecision::F32, TrainingPrecision::Bf16}) {
    if (!training_precision_supported(precision)) continue;
    TrainingSession training(arch, {}, {.threads = 2, .precision = precision});
    Gradients g(arch);
    training.forward_backward(model.weights, {current, target, labels, {}}, g, 1);
    const test::AllocationScope scope;
    training.forward_backward(model.weights, {current, target, labels, {}}, g, 2);
    EXPECT_EQ(scope.count(), 0u) << training_precision_name(precision);
  }
}

}  // namespace
}  // namespace seegrasp::nn
