// The whole Siamese network: sessions against the naive double reference, finite-difference
// gradients of the full network, the shared-target shortcut, determinism across thread counts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "kernel_table.hpp"
#include "reference.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/kernels.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/training_session.hpp"

namespace seegrasp::nn {
namespace {

using reference::Vec;

// Small enough for finite differences of the whole network in double.
Architecture tiny(PixelFormat format) {
  return Architecture{.input_size = 64,
                      .pixel_format = format,
                      .width_multiplier = 0.0625,
                      .head_hidden = {12, 8},
                      .dropout = 0.0};
}

struct Images {
  std::vector<std::vector<std::uint8_t>> data;
  std::vector<ImageView> views;
  Images(int count, const Architecture& a, std::uint64_t seed) {
    for (int i = 0; i < count; ++i) {
      data.push_back(reference::random_image(a.input_size, a.input_channels(), seed + i));
    }
    for (auto& d : data)
      views.push_back({d.data(), a.input_size, a.input_size, a.input_channels()});
  }
};

std::vector<std::array<float, 4>> random_labels(int count, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<std::array<float, 4>> labels(count);
  for (auto& l : labels)
    for (auto& v : l) v = static_cast<float>(rng.uniform());
  return labels;
}

double reference_loss(const Model& m, const reference::Weights& w, const Images& current,
                      const Images& target, const std::vector<std::array<float, 4>>& labels,
                      reference::Rounding round = nullptr,
                      const std::vector<float>& yaw_labels = {}) {
  double sum = 0;
  const int b = static_cast<int>(current.views.size());
  for (int n = 0; n < b; ++n) {
    const auto& t = target.views[target.views.size() == 1 ? 0 : n];
    const Vec y = reference::network(m.architecture, w,
                                     reference::preprocess(current.views[n], m.input_normalization),
                                     reference::preprocess(t, m.input_normalization), round);
    for (int k = 0; k < 4; ++k) sum += (y[k] - labels[n][k]) * (y[k] - labels[n][k]);
    if (m.architecture.yaw_output) sum += (y[4] - yaw_labels[n]) * (y[4] - yaw_labels[n]);
  }
  return sum / (double(m.architecture.outputs()) * b);
}

double max_relative_difference(const Parameters& a, const Parameters& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.tensor_count(); ++i) {
    double diff = 0, scale = 1e-20;
    for (std::size_t j = 0; j < a.tensors()[i].size(); ++j) {
      diff = std::max(diff, double(std::abs(a.tensors()[i].values[j] - b.tensors()[i].values[j])));
      scale = std::max(scale, double(std::abs(b.tensors()[i].values[j])));
    }
    worst = std::max(worst, diff / scale);
  }
  return worst;
}

class Network : public ::testing::TestWithParam<PixelFormat> {};

TEST_P(Network, PairForwardMatchesNaiveReference) {
  Model model = Model::random(tiny(GetParam()), 1);
  model.input_normalization = {{0.4f, 0.5f, 0.3f}, {0.25f, 0.2f, 0.3f}};
  const reference::Weights w(model.weights);
  Images images(2, model.architecture, 100);
  InferenceSession session(model, {.threads = 2});
  const RawOutput y = session.predict_pair(images.views[0], images.views[1]);
  const Vec expected = reference::network(
      model.architecture, w, reference::preprocess(images.views[0], model.input_normalization),
      reference::preprocess(images.views[1], model.input_normalization));
  double scale = 0;
  for (double v : expected) scale = std::max(scale, std::abs(v));
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(y[k], expected[k], 1e-5 * scale) << k;
}

TEST_P(Network, CachedTargetTickEqualsPairForward) {
  const Model model = Model::random(tiny(GetParam()), 2);
  Images images(3, model.architecture, 200);
  for (const int threads : {1, 2, 3}) {
    InferenceSession session(model, {.threads = threads});
    EXPECT_FALSE(session.has_target());
    EXPECT_THROW(session.predict(images.views[0]), ConfigError);
    session.set_target(images.views[2]);
    for (int i = 0; i < 2; ++i) {
      const RawOutput tick = session.predict(images.views[i]);
      const RawOutput pair = session.predict_pair(images.views[i], images.views[2]);
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(tick[k], pair[k], 1e-6 + 1e-5 * std::abs(pair[k]));
    }
    // predict_pair with another target leaves the cache alone.
    const RawOutput before = session.predict(images.views[0]);
    (void)session.predict_pair(images.views[0], images.views[1]);
    EXPECT_EQ(session.predict(images.views[0]), before);
  }
}

TEST_P(Network, TrainingForwardMatchesInference) {
  const Model model = Model::random(tiny(GetParam()), 3);
  Images current(3, model.architecture, 300), target(3, model.architecture, 400);
  TrainingSession training(model.architecture, model.input_normalization, {.threads = 2});
  std::vector<std::array<float, 4>> out(3);
  training.evaluate(model.weights, {current.views, target.views, {}, {}}, out);
  InferenceSession inference(model, {.threads = 2});
  for (int n = 0; n < 3; ++n) {
    const RawOutput y = inference.predict_pair(current.views[n], target.views[n]);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(out[n][k], y[k], 1e-6 + 1e-5 * std::abs(y[k]));
  }
}

// d loss / d w against central differences of the double reference, on sampled coordinates of
// every tensor. A coordinate whose difference quotient changes with the step sits on a ReLU or
// max-pool kink and is skipped (rare: the step is 1e-5).
void check_gradients_by_finite_differences(PixelFormat format, bool shared, bool yaw = false) {
  Architecture a = tiny(format);
  a.yaw_output = yaw;
  Model model = Model::random(a, 4);
  Images current(2, model.architecture, 500), target(shared ? 1 : 2, model.architecture, 600);
  const auto labels = random_labels(2, 7);
  const std::vector<float> yaw_labels = yaw ? std::vector<float>{0.2f, 0.9f} : std::vector<float>{};
  TrainingSession training(model.architecture, model.input_normalization, {.threads = 2});
  Gradients g(model.architecture);
  const double loss = training.forward_backward(
      model.weights, {current.views, target.views, labels, yaw_labels}, g);

  reference::Weights w(model.weights);
  const auto reference_loss = [&](const Model& m, const reference::Weights& weights,
                                  const Images& c, const Images& t,
                                  const std::vector<std::array<float, 4>>& l) {
    return seegrasp::nn::reference_loss(m, weights, c, t, l, nullptr, yaw_labels);
  };
  EXPECT_NEAR(loss, reference_loss(model, w, current, target, labels), 1e-6 * (1 + loss));
  Rng pick(8);
  int checked = 0, skipped = 0;
  for (std::size_t t = 0; t < w.tensors.size(); ++t) {
    const std::size_t n = w.tensors[t].size();
    double scale = 1e-12, worst = 0;
    std::vector<std::pair<double, double>> pairs;
    for (int s = 0; s < 6; ++s) {
      const std::size_t j = pick.below(n);
      const double x0 = w.tensors[t][j];
      const auto at = [&](double eps) {
        w.tensors[t][j] = x0 + eps;
        const double up = reference_loss(model, w, current, target, labels);
        w.tensors[t][j] = x0 - eps;
        const double down = reference_loss(model, w, current, target, labels);
        w.tensors[t][j] = x0;
        return (up - down) / (2 * eps);
      };
      const double d1 = at(1e-5), d2 = at(2e-5);
      if (std::abs(d1 - d2) > 1e-3 * std::abs(d1) + 1e-9) {
        ++skipped;
        continue;
      }
      ++checked;
      pairs.push_back({g.tensors()[t].values[j], d1});
      scale = std::max(scale, std::abs(d1));
    }
    for (const auto& [analytic, numeric] : pairs) {
      worst = std::max(worst, std::abs(analytic - numeric) / scale);
    }
    EXPECT_LT(worst, 1e-3) << model.weights.tensors()[t].name;
  }
  EXPECT_GT(checked, 4 * skipped) << "too many coordinates on kinks";
}

TEST_P(Network, GradientsMatchFiniteDifferencesWithSharedTarget) {
  check_gradients_by_finite_differences(GetParam(), /*shared=*/true);
}

TEST_P(Network, GradientsMatchFiniteDifferencesWithPerSampleTargets) {
  check_gradients_by_finite_differences(GetParam(), /*shared=*/false);
}

// The fifth output (the yaw rate) joins the loss and its gradient reaches every weight.
TEST_P(Network, GradientsMatchFiniteDifferencesWithTheYawOutput) {
  check_gradients_by_finite_differences(GetParam(), /*shared=*/true, /*yaw=*/true);
}

TEST_P(Network, YawOutputOfTrainingAndInferenceAgree) {
  Architecture a = tiny(GetParam());
  a.yaw_output = true;
  const Model model = Model::random(a, 11);
  Images current(3, model.architecture, 900), target(1, model.architecture, 901);
  TrainingSession training(model.architecture, model.input_normalization, {.threads = 2});
  std::vector<std::array<float, 4>> out(3);
  std::vector<float> yaw(3);
  training.evaluate(model.weights, {current.views, target.views, {}, {}}, out, yaw);
  InferenceSession inference(model, {.threads = 2});
  inference.set_target(target.views[0]);
  for (int n = 0; n < 3; ++n) {
    const RawOutput y = inference.predict(current.views[n]);
    const auto all = inference.last_outputs();
    ASSERT_EQ(all.size(), 5u);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(all[k], y[k]);
    EXPECT_NEAR(all[4], yaw[n], 1e-6 + 1e-5 * std::abs(yaw[n]));
  }
  // A batch without its yaw labels is refused for a yaw network, and one with them for another.
  Gradients g(model.architecture);
  const auto labels = random_labels(3, 2);
  EXPECT_THROW(training.forward_backward(model.weights, {current.views, target.views, labels, {}}, g),
               ConfigError);
  TrainingSession plain(tiny(GetParam()), model.input_normalization, {.threads = 2});
  const Model four = Model::random(tiny(GetParam()), 11);
  Gradients g4(four.architecture);
  EXPECT_THROW(plain.forward_backward(four.weights, {current.views, target.views, labels, yaw}, g4),
               ConfigError);
}

// The bf16 forward pass against the reference with every product's operands rounded as the
// kernels round them: only float32 summation differs (and, rarely, an activation whose float32
// and double values round to different bf16 neighbours), while bf16 itself moves the loss far
// more (checked too), so the tolerance tells a right rounding from a wrong one.
TEST_P(Network, Bf16ForwardMatchesTheReferenceWithRoundedOperands) {
  if (!training_precision_supported(TrainingPrecision::Bf16)) GTEST_SKIP() << "no AVX-512 BF16";
  Model model = Model::random(tiny(GetParam()), 4);
  Images current(3, model.architecture, 500), target(3, model.architecture, 600);
  const auto labels = random_labels(3, 7);
  TrainingSession training(model.architecture, model.input_normalization,
                           {.threads = 2, .precision = TrainingPrecision::Bf16});
  Gradients g(model.architecture);
  const double loss =
      training.forward_backward(model.weights, {current.views, target.views, labels, {}}, g);
  const reference::Weights w(model.weights);
  const double rounded = reference_loss(model, w, current, target, labels, reference::bf16_round);
  const double exact = reference_loss(model, w, current, target, labels);
  std::printf("[ bf16     ] loss %.9g, reference with rounded operands %.9g, exact %.9g\n", loss,
              rounded, exact);
  EXPECT_NEAR(loss, rounded, 1e-5 * rounded);
  EXPECT_GT(std::abs(loss - exact), 10 * std::abs(loss - rounded));
}


INSTANTIATE_TEST_SUITE_P(GrayAndRgb, Network,
                         ::testing::Values(PixelFormat::Gray, PixelFormat::Rgb),
                         [](const auto& info) {
                           return std::string(pixel_format_name(info.param));
                         });

// The inference branch's kernels on the input sizes they were built for (224: Winograd F(3,5)
// for conv 2 and F(4,3) for conv 3-5; 128: smaller tiles), narrow enough for the double
// reference: every kernel copy the CPU runs, Winograd and direct, against the reference, the
// cached tick against the pair forward, and the tick bit-identical for any thread count.
class InferenceKernels : public ::testing::TestWithParam<int> {};

TEST_P(InferenceKernels, EveryCopyAndMethodMatchesTheNaiveReferenceAndIgnoresThreadCount) {
  const Architecture a{.input_size = GetParam(),
                       .pixel_format = PixelFormat::Rgb,
                       .width_multiplier = 0.125,
                       .head_hidden = {16, 8},
                       .dropout = 0.0};
  Model model = Model::random(a, 9);
  model.input_normalization = {{0.4f, 0.5f, 0.3f}, {0.25f, 0.2f, 0.3f}};
  const reference::Weights w(model.weights);
  Images images(3, a, 900);
  std::vector<Vec> expected;
  for (int i = 0; i < 2; ++i) {
    expected.push_back(reference::network(
        a, w, reference::preprocess(images.views[i], model.input_normalization),
        reference::preprocess(images.views[2], model.input_normalization)));
  }
  const KernelIsa before = kernel_isa();
  for (const KernelIsa isa : detail::supported_kernel_isas()) {
    detail::set_kernel_isa(isa);
    for (const bool winograd : {true, false}) {
      const std::string what = std::string(kernel_isa_name(isa)) +
                               (winograd ? " winograd" : " direct") + " at " +
                               std::to_string(a.input_size);
      std::vector<RawOutput> ticks;
      // Thread counts: the bit-identity check runs on the Winograd sessions (the default).
      for (const int threads : winograd ? std::vector<int>{1, 2, 3} : std::vector<int>{1}) {
        InferenceSession session(model, {.threads = threads, .winograd = winograd});
        EXPECT_EQ(session.kernel_isa(), isa);
        int winograd_layers = 0;
        for (int l = 0; l < kConvLayers; ++l) {
          winograd_layers += session.convolution_method(l).starts_with("winograd") ? 1 : 0;
        }
        if (winograd) {
          EXPECT_GE(winograd_layers, 3) << what;
        } else {
          EXPECT_EQ(winograd_layers, 0) << what;
        }
        session.set_target(images.views[2]);
        for (int i = 0; i < 2; ++i) {
          const RawOutput pair = session.predict_pair(images.views[i], images.views[2]);
          const RawOutput tick = session.predict(images.views[i]);
          double scale = 0;
          for (double v : expected[i]) scale = std::max(scale, std::abs(v));
          for (int k = 0; k < 4; ++k) {
            EXPECT_NEAR(pair[k], expected[i][k], 1e-5 * scale) << what << " output " << k;
            EXPECT_NEAR(tick[k], pair[k], 1e-6 + 1e-5 * std::abs(pair[k])) << what;
          }
          if (threads == 1) {
            ticks.push_back(tick);
          } else {
            EXPECT_EQ(tick, ticks[i]) << what << ": " << threads << " threads";
          }
        }
      }
    }
  }
  detail::set_kernel_isa(before);
}

INSTANTIATE_TEST_SUITE_P(PaperAndSmallInputs, InferenceKernels, ::testing::Values(224, 128));

TEST(TrainingSession, SharedTargetGivesTheGradientOfTheRepeatedTarget) {
  const Model model = Model::random(tiny(PixelFormat::Rgb), 5);
  Images current(5, model.architecture, 700), one(1, model.architecture, 800);
  // The same image at five different addresses is the per-sample path.
  std::vector<std::vector<std::uint8_t>> copies(5, one.data[0]);
  std::vector<ImageView> repeated;
  for (auto& c : copies) repeated.push_back({c.data(), 64, 64, 3});
  const auto labels = random_labels(5, 9);
  TrainingSession training(model.architecture, {}, {.threads = 2});
  Gradients shared(model.architecture), separate(model.architecture);
  const double l1 =
      training.forward_backward(model.weights, {current.views, one.views, labels, {}}, shared);
  const double l2 =
      training.forward_backward(model.weights, {current.views, repeated, labels, {}}, separate);
  EXPECT_NEAR(l1, l2, 1e-6 * l1);
  EXPECT_LT(max_relative_difference(shared, separate), 1e-5);
}

TEST(TrainingSession, StepIsBitIdenticalForAnyThreadCount) {
  Architecture a = tiny(PixelFormat::Gray);
  a.dropout = 0.3;
  const Model model = Model::random(a, 6);
  Images current(19, a, 900), target(1, a, 1000);
  const auto labels = random_labels(19, 10);
  for (const TrainingPrecision precision : {TrainingPrecision::F32, TrainingPrecision::Bf16}) {
    if (!training_precision_supported(precision)) continue;
    std::vector<Gradients> results;
    std::vector<double> losses;
    for (const int threads : {1, 2, 3, 5}) {
      TrainingSession training(a, {}, {.threads = threads, .precision = precision});
      Gradients g(a);
      losses.push_back(
          training.forward_backward(model.weights, {current.views, target.views, labels, {}}, g, 77));
      results.push_back(std::move(g));
    }
    for (std::size_t r = 1; r < results.size(); ++r) {
      EXPECT_EQ(losses[r], losses[0]) << training_precision_name(precision);
      for (std::size_t t = 0; t < results[0].tensor_count(); ++t) {
        EXPECT_EQ(results[r].tensors()[t].values, results[0].tensors()[t].values)
            << results[0].tensors()[t].name << " differs with thread count #" << r << " in "
            << training_precision_name(precision);
      }
    }
  }
}

TEST(TrainingSession, DropoutIsSeededAndOffInEvaluation) {
  Architecture a = tiny(PixelFormat::Gray);
  a.dropout = 0.5;
  const Model model = Model::random(a, 7);
  Images current(4, a, 1100), target(1, a, 1200);
  const auto labels = random_labels(4, 11);
  TrainingSession training(a, {}, {.threads = 2});
  Gradients g1(a), g2(a), g3(a);
  const double l1 =
      training.forward_backward(model.weights, {current.views, target.views, labels, {}}, g1, 1);
  const double l2 =
      training.forward_backward(model.weights, {current.views, target.views, labels, {}}, g2, 1);
  const double l3 =
      training.forward_backward(model.weights, {current.views, target.views, labels, {}}, g3, 2);
  EXPECT_EQ(l1, l2);
  EXPECT_NE(l1, l3);
  const double e1 = training.evaluate(model.weights, {current.views, target.views, labels, {}});
  Model no_dropout = model;
  no_dropout.architecture.dropout = 0.0;
  TrainingSession plain(no_dropout.architecture, {}, {.threads = 2});
  EXPECT_EQ(e1, plain.evaluate(model.weights, {current.views, target.views, labels, {}}));
}

TEST(TrainingSession, GradientsAccumulateAcrossCalls) {
  const Model model = Model::random(tiny(PixelFormat::Gray), 8);
  Images current(3, model.architecture, 1300), target(1, model.architecture, 1400);
  const auto labels = random_labels(3, 12);
  TrainingSession training(model.architecture, {}, {.threads = 2});
  Gradients once(model.architecture), twice(model.architecture);
  training.forward_backward(model.weights, {current.views, target.views, labels, {}}, once);
  training.forward_backward(model.weights, {current.views, target.views, labels, {}}, twice);
  training.forward_backward(model.weights, {current.views, target.views, labels, {}}, twice);
  once.scale(2.0f);
  EXPECT_LT(max_relative_difference(twice, once), 1e-6);
}

TEST(TrainingSession, RefusesInconsistentBatches) {
  const Architecture a = tiny(PixelFormat::Gray);
  const Model model = Model::random(a, 9);
  Images current(2, a, 1500), target(1, a, 1600);
  Images rgb(1, tiny(PixelFormat::Rgb), 1700);
  const auto labels = random_labels(2, 13);
  TrainingSession training(a, {}, {.threads = 1});
  Gradients g(a);
  EXPECT_THROW(training.forward_backward(model.weights, {{}, target.views, {}, {}}, g), ConfigError);
  EXPECT_THROW(training.forward_backward(
                   model.weights, {current.views, target.views, std::span(labels).first(1), {}}, g),
               ConfigError);
  try {
    training.forward_backward(model.weights, {current.views, rgb.views, labels, {}}, g);
    FAIL() << "an RGB target for a gray model was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("target[0]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected 64x64 with 1 channel"), std::string::npos)
        << e.what();
  }
  Gradients wrong(tiny(PixelFormat::Rgb));
  EXPECT_THROW(
      training.forward_backward(model.weights, {current.views, target.views, labels, {}}, wrong),
      ConfigError);
}

}  // namespace
}  // namespace seegrasp::nn
