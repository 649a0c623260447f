// Adam and SGD against their formulas in double, state save/load resuming bit-identically, and
// the step schedule.
#include "seegrasp/nn/optimizer.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"

namespace seegrasp::nn {
namespace {

Architecture tiny() {
  return Architecture{.input_size = 64,
                      .pixel_format = PixelFormat::Gray,
                      .width_multiplier = 0.0625,
                      .head_hidden = {8},
                      .dropout = 0.0};
}

void fill(Parameters& p, std::uint64_t seed, double scale) {
  for (std::size_t i = 0; i < p.tensor_count(); ++i) {
    Rng rng = Rng::for_item(seed, i);
    for (auto& v : p.tensors()[i].values) v = static_cast<float>(rng.uniform(-scale, scale));
  }
}

std::filesystem::path temp(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("seegrasp-nn-opt-" + std::to_string(getpid()) + "-" + name);
}

TEST(Adam, FollowsTorchsUpdateFormula) {
  const AdamConfig config{.learning_rate = 1e-3, .beta1 = 0.9, .beta2 = 0.999, .epsilon = 1e-8};
  Parameters w(tiny()), g(tiny());
  fill(w, 1, 0.5);
  Parameters start = w;
  Adam adam(w, config);
  // Reference in double on the first tensor.
  const std::size_t n = w.tensors()[0].size();
  std::vector<double> rw(start.tensors()[0].values.begin(), start.tensors()[0].values.end()),
      m(n, 0.0), v(n, 0.0);
  for (int t = 1; t <= 5; ++t) {
    fill(g, 100 + t, 1e-2 * t);
    adam.step(w, g, 2);
    for (std::size_t j = 0; j < n; ++j) {
      const double gj = g.tensors()[0].values[j];
      m[j] = 0.9 * m[j] + 0.1 * gj;
      v[j] = 0.999 * v[j] + 0.001 * gj * gj;
      const double mhat = m[j] / (1 - std::pow(0.9, t));
      const double denom = std::sqrt(v[j]) / std::sqrt(1 - std::pow(0.999, t)) + 1e-8;
      rw[j] -= 1e-3 / (1 - std::pow(0.9, t)) * m[j] / denom;
      (void)mhat;
    }
  }
  EXPECT_EQ(adam.steps(), 5);
  for (std::size_t j = 0; j < n; ++j) EXPECT_NEAR(w.tensors()[0].values[j], rw[j], 1e-6);
  // The first step moves every weight with a non-zero gradient by about lr.
  Parameters w1 = start;
  Adam fresh(w1, config);
  fill(g, 7, 1.0);
  fresh.step(w1, g);
  EXPECT_NEAR(std::abs(w1.tensors()[2].values[0] - start.tensors()[2].values[0]), 1e-3, 1e-6);
}

TEST(Adam, StepDoesNotDependOnTheThreadCount) {
  Parameters w(tiny()), g(tiny());
  fill(w, 2, 0.5);
  fill(g, 3, 0.1);
  Parameters w1 = w, w2 = w;
  Adam a1(w), a2(w);
  a1.step(w1, g, 1);
  a2.step(w2, g, 3);
  for (std::size_t i = 0; i < w.tensor_count(); ++i) {
    EXPECT_EQ(w1.tensors()[i].values, w2.tensors()[i].values);
  }
}

TEST(Adam, SavedStateResumesBitIdentically) {
  Parameters w(tiny()), g(tiny());
  fill(w, 4, 0.5);
  Adam adam(w, {.learning_rate = 3e-4});
  for (int t = 0; t < 3; ++t) {
    fill(g, 10 + t, 0.1);
    adam.step(w, g);
  }
  adam.set_learning_rate(1.5e-4);
  const auto path = temp("adam.safetensors");
  adam.save(path);
  Parameters resumed_w = w;
  Adam resumed(w);  // fresh, then loaded
  resumed.load(path);
  std::filesystem::remove(path);
  EXPECT_EQ(resumed.steps(), 3);
  EXPECT_EQ(resumed.config(), adam.config());
  for (int t = 3; t < 6; ++t) {
    fill(g, 10 + t, 0.1);
    adam.step(w, g);
    resumed.step(resumed_w, g);
  }
  for (std::size_t i = 0; i < w.tensor_count(); ++i) {
    EXPECT_EQ(w.tensors()[i].values, resumed_w.tensors()[i].values) << w.tensors()[i].name;
    EXPECT_EQ(adam.second_moments()[i].values, resumed.second_moments()[i].values);
  }
}

TEST(Adam, LoadRefusesStateOfAnotherNetworkNamingTheTensor) {
  Parameters w(tiny());
  Adam adam(w);
  const auto path = temp("other.safetensors");
  Architecture other = tiny();
  other.head_hidden = {9};
  Adam(Parameters(other)).save(path);
  try {
    adam.load(path);
    FAIL() << "state of another network was accepted";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("tensor exp_avg.head.0.weight has shape [9,1152], "
                                         "expected [8,1152]"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_EQ(adam.steps(), 0);
}

TEST(Adam, RefusesMismatchedLayoutsAndBadConfig) {
  Parameters w(tiny());
  Architecture other = tiny();
  other.head_hidden = {9};
  Parameters g(other);
  Adam adam(w);
  EXPECT_THROW(adam.step(w, g), ConfigError);
  EXPECT_THROW(Adam(w, {.beta2 = 1.0}), ConfigError);
  EXPECT_THROW(adam.set_learning_rate(-1), ConfigError);
}

TEST(Sgd, SubtractsTheScaledGradient) {
  Parameters w(tiny()), g(tiny());
  fill(w, 5, 0.5);
  fill(g, 6, 0.5);
  Parameters before = w;
  Sgd sgd(0.1);
  sgd.step(w, g);
  for (std::size_t i = 0; i < w.tensor_count(); ++i)
    for (std::size_t j = 0; j < w.tensors()[i].size(); ++j)
      EXPECT_FLOAT_EQ(w.tensors()[i].values[j],
                      before.tensors()[i].values[j] - 0.1f * g.tensors()[i].values[j]);
}

TEST(StepLrSchedule, HalvesEveryStepEpochs) {
  const StepLrSchedule s{.initial_lr = 1e-4, .gamma = 0.5, .step_epochs = 3};
  EXPECT_DOUBLE_EQ(s.at_epoch(0), 1e-4);
  EXPECT_DOUBLE_EQ(s.at_epoch(2), 1e-4);
  EXPECT_DOUBLE_EQ(s.at_epoch(3), 5e-5);
  EXPECT_DOUBLE_EQ(s.at_epoch(7), 2.5e-5);
  EXPECT_THROW(s.at_epoch(-1), ConfigError);
  EXPECT_THROW((StepLrSchedule{.step_epochs = 0}.validate()), ConfigError);
}

}  // namespace
}  // namespace seegrasp::nn
