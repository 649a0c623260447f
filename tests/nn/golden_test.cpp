// Parity with PyTorch (tools/make_nn_golden.py): the same network built in torch, random init,
// fixed inputs. Forward within 1e-4, gradients within 1e-3 (relative to the largest value of the
// tensor), optimiser steps on torch's own gradients within float rounding; and `seegrasp
// predict` on the torch-written model file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/optimizer.hpp"
#include "seegrasp/nn/safetensors.hpp"
#include "seegrasp/nn/training_precision.hpp"
#include "seegrasp/nn/training_session.hpp"

namespace seegrasp::nn {
namespace {

namespace fs = std::filesystem;
const fs::path kGolden = fs::path(SEEGRASP_SOURCE_DIR) / "tests" / "nn" / "golden";

struct Golden {
  explicit Golden(const std::string& variant)
      : reader(safetensors::Reader::open(kGolden / ("golden_" + variant + ".safetensors"))) {
    side = std::stoi(reader.metadata().at("input_size"));
    model = load_model(kGolden / ("torch_model_" + variant + ".safetensors"), {.input_size = side});
    const auto mean = nlohmann::json::parse(reader.metadata().at("input_mean"));
    const auto std = nlohmann::json::parse(reader.metadata().at("input_std"));
    for (std::size_t c = 0; c < mean.size(); ++c) {
      model.input_normalization.mean[c] = mean[c].get<float>();
      model.input_normalization.std[c] = std[c].get<float>();
    }
    channels = model.architecture.input_channels();
    for (const char* name : {"current", "target"}) {
      const auto values = reader.read_f32(name);
      std::vector<std::uint8_t> bytes(values.begin(), values.end());
      const std::size_t image = std::size_t(side) * side * channels;
      for (std::size_t i = 0; i < values.size() / image; ++i) {
        images.push_back(
            std::vector<std::uint8_t>(bytes.begin() + i * image, bytes.begin() + (i + 1) * image));
      }
    }
    for (auto& d : images) views.push_back({d.data(), side, side, channels});
    const auto l = reader.read_f32("labels");
    for (std::size_t i = 0; i < l.size() / 4; ++i)
      labels.push_back({l[4 * i], l[4 * i + 1], l[4 * i + 2], l[4 * i + 3]});
    batch = static_cast<int>(labels.size());
  }
  std::span<const ImageView> current() const { return std::span(views).first(batch); }
  std::span<const ImageView> target() const { return std::span(views).subspan(batch, 1); }
  std::vector<float> tensor(const std::string& name) const { return reader.read_f32(name); }

  safetensors::Reader reader;
  Model model;
  int side = 0, channels = 0, batch = 0;
  std::vector<std::vector<std::uint8_t>> images;
  std::vector<ImageView> views;
  std::vector<std::array<float, 4>> labels;
};

// max |a - b| / max |b|
double relative(std::span<const float> a, std::span<const float> b) {
  double diff = 0, scale = 1e-30;
  for (std::size_t i = 0; i < b.size(); ++i) {
    diff = std::max(diff, double(std::abs(a[i] - b[i])));
    scale = std::max(scale, double(std::abs(b[i])));
  }
  return diff / scale;
}

class Golden_ : public ::testing::TestWithParam<std::string> {};

TEST_P(Golden_, ForwardMatchesPyTorch) {
  const Golden g(GetParam());
  const auto expected = g.tensor("output");
  InferenceSession session(g.model, {.threads = 2});
  session.set_target(g.target()[0]);
  std::vector<float> pair, tick;
  for (int n = 0; n < g.batch; ++n) {
    const auto y = session.predict_pair(g.current()[n], g.target()[0]);
    const auto t = session.predict(g.current()[n]);
    pair.insert(pair.end(), y.begin(), y.end());
    tick.insert(tick.end(), t.begin(), t.end());
  }
  EXPECT_LE(relative(pair, expected), 1e-4);
  EXPECT_LE(relative(tick, expected), 1e-4);
  std::printf("[ golden   ] %s forward: relative error %.2e (pair), %.2e (cached-target tick)\n",
              GetParam().c_str(), relative(pair, expected), relative(tick, expected));
  TrainingSession training(g.model.architecture, g.model.input_normalization, {.threads = 2});
  std::vector<std::array<float, 4>> out(g.batch);
  const double loss = training.evaluate(g.model.weights, {g.current(), g.target(), g.labels, {}}, out);
  EXPECT_LE(relative({&out[0][0], expected.size()}, expected), 1e-4);
  EXPECT_NEAR(loss, g.tensor("loss")[0], 1e-4 * g.tensor("loss")[0]);
}

TEST_P(Golden_, GradientsMatchPyTorchWithSharedAndPerSampleTargets) {
  const Golden g(GetParam());
  TrainingSession training(g.model.architecture, g.model.input_normalization, {.threads = 2});
  const std::vector<ImageView> repeated(g.batch, g.target()[0]);
  for (const auto targets : {g.target(), std::span<const ImageView>(repeated)}) {
    Gradients grads(g.model.architecture);
    const double loss =
        training.forward_backward(g.model.weights, {g.current(), targets, g.labels, {}}, grads);
    EXPECT_NEAR(loss, g.tensor("loss")[0], 1e-4 * g.tensor("loss")[0]);
    double worst = 0;
    for (const auto& t : grads.tensors()) {
      const double e = relative(t.span(), g.tensor("grad." + t.name));
      worst = std::max(worst, e);
      EXPECT_LE(e, 1e-3) << t.name
                         << (targets.size() == 1 ? " (shared target)" : " (per-sample targets)");
    }
    std::printf("[ golden   ] %s gradients, %s: worst tensor relative error %.2e\n",
                GetParam().c_str(), targets.size() == 1 ? "shared target" : "per-sample targets",
                worst);
  }
}

// bf16 products against torch's float32 gradients. The tolerance derived from bf16: every
// weighted layer on a gradient's path rounds both operands of its products to bfloat16 (2 u_b,
// u_b = 2^-8, relative to the terms' magnitude, for which the tensor's largest gradient stands
// in). Where rounding flips the forward pass's max-pool and ReLU decisions, gradients move by
// more than that: the gray variant's inputs are not centred (mean 0, std 1), so conv 1's outputs
// share a large offset and nearly tie in the pools' windows. There, torch's own bf16 autocast
// (bf16grad.*) is the yardstick: ours must stay as close to float32 as it is.
TEST_P(Golden_, Bf16GradientsMatchPyTorchWithinBf16PrecisionOrTorchsOwnBf16) {
  if (!training_precision_supported(TrainingPrecision::Bf16)) GTEST_SKIP() << "no AVX-512 BF16";
  const Golden g(GetParam());
  const double bound = 2 * 0x1p-8 * (kConvLayers + g.model.architecture.head_layers());
  TrainingSession training(g.model.architecture, g.model.input_normalization,
                           {.threads = 2, .precision = TrainingPrecision::Bf16});
  Gradients grads(g.model.architecture);
  const double loss =
      training.forward_backward(g.model.weights, {g.current(), g.target(), g.labels, {}}, grads);
  EXPECT_NEAR(loss, g.tensor("loss")[0], bound * g.tensor("loss")[0]);
  double worst = 0, torch_worst = 0;
  for (const auto& t : grads.tensors()) {
    const auto exact = g.tensor("grad." + t.name);
    const double ours = relative(t.span(), exact);
    const double torch = relative(g.tensor("bf16grad." + t.name), exact);
    worst = std::max(worst, ours);
    torch_worst = std::max(torch_worst, torch);
    std::printf("[ golden   ] %s bf16 %-18s ours %.2e, torch autocast %.2e\n", GetParam().c_str(),
                t.name.c_str(), ours, torch);
  }
  EXPECT_LE(worst, std::max(bound, torch_worst));
  if (GetParam() == "rgb") {
    EXPECT_LE(worst, bound);  // centred inputs: within bf16's own bound
  }
  std::printf("[ golden   ] %s bf16 gradients: worst tensor %.2e (bound %.2e, torch's bf16 %.2e)\n",
              GetParam().c_str(), worst, bound, torch_worst);
}

// The optimisers on torch's gradients: only the update formulas are compared.
TEST_P(Golden_, OneSgdAndOneAdamStepMatchPyTorch) {
  const Golden g(GetParam());
  Gradients torch_grads(g.model.architecture);
  for (auto& t : torch_grads.tensors()) {
    const auto v = g.tensor("grad." + t.name);
    std::copy(v.begin(), v.end(), t.values.begin());
  }
  Parameters sgd_weights = g.model.weights, adam_weights = g.model.weights;
  Sgd(std::stod(g.reader.metadata().at("sgd_lr"))).step(sgd_weights, torch_grads);
  const double adam_lr = std::stod(g.reader.metadata().at("adam_lr"));
  Adam(adam_weights, {.learning_rate = adam_lr}).step(adam_weights, torch_grads);
  for (std::size_t i = 0; i < sgd_weights.tensor_count(); ++i) {
    const auto& name = sgd_weights.tensors()[i].name;
    const auto sgd = g.tensor("sgd." + name), adam = g.tensor("adam." + name);
    for (std::size_t j = 0; j < sgd.size(); ++j) {
      ASSERT_NEAR(sgd_weights.tensors()[i].values[j], sgd[j], 1e-6) << name << "[" << j << "]";
      ASSERT_NEAR(adam_weights.tensors()[i].values[j], adam[j], 1e-3 * adam_lr)
          << name << "[" << j << "]";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, Golden_, ::testing::Values("rgb", "gray"));

#ifdef SEEGRASP_CLI
std::string run(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  char buffer[4096];
  while (pipe && fgets(buffer, sizeof buffer, pipe)) out += buffer;
  if (!pipe || pclose(pipe) != 0) ADD_FAILURE() << "failed: " << command << "\n" << out;
  return out;
}

// The torch-written gray model (no metadata: architecture from the shapes, input size from the
// image), and the RGB model saved with our metadata (its mean/std), read from PNG files.
TEST(PredictCommand, MatchesPyTorchOnTorchWrittenAndSavedModels) {
  for (const std::string variant : {"gray", "rgb"}) {
    const Golden g(variant);
    fs::path model = kGolden / ("torch_model_" + variant + ".safetensors");
    const fs::path saved = fs::temp_directory_path() /
                           ("seegrasp-golden-" + std::to_string(getpid()) + ".safetensors");
    if (variant == "rgb") {
      save_model(g.model, saved);
      model = saved;
    }
    const std::string out =
        run(std::string(SEEGRASP_CLI) + " predict --threads 2 --model " + model.string() +
            " --current " + (kGolden / (variant + "_current0.png")).string() + " --target " +
            (kGolden / (variant + "_target.png")).string());
    fs::remove(saved);
    const auto json = nlohmann::json::parse(out);
    const auto raw = json.at("raw").get<std::vector<float>>();
    const auto expected = g.tensor("output");
    ASSERT_EQ(raw.size(), 4u);
    EXPECT_LE(relative(raw, std::span(expected).first(4)), 1e-4) << variant << ": " << out;
  }
}

TEST(PredictCommand, RefusesAnImageOfTheWrongSizeNamingTheFile) {
  const std::string out = run(std::string(SEEGRASP_CLI) + " predict --model " +
                              (kGolden / "torch_model_rgb.safetensors").string() + " --current " +
                              (kGolden / "rgb_current0.png").string() + " --target " +
                              (kGolden / "gray_target.png").string() + " 2>&1 || true");
  EXPECT_NE(out.find("gray_target.png: image is 96x96, expected 64x64"), std::string::npos) << out;
}
#endif

}  // namespace
}  // namespace seegrasp::nn
