// The trainer against PyTorch: tests/train/golden/ holds a dataset, initial weights written by
// torch, and the weights torch reached after 6 SGD and 6 Adam steps on the same batches
// (tools/train_parity.py golden tests/train/golden writes them). No torch needed here.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/safetensors.hpp"
#include "seegrasp/train/trainer.hpp"
#include "train_fixture.hpp"

namespace seegrasp::train {
namespace {

namespace fs = std::filesystem;
const fs::path kGolden = fs::path(SEEGRASP_SOURCE_DIR) / "tests/train/golden";

std::vector<double> logged_train_losses(const fs::path& log) {
  std::ifstream in(log);
  std::string line;
  std::getline(in, line);  // header
  std::vector<double> out;
  while (std::getline(in, line)) {
    std::stringstream cells(line);
    std::string cell;
    for (int i = 0; i < 4; ++i) std::getline(cells, cell, ',');
    out.push_back(std::stod(cell));
  }
  return out;
}

class Parity : public ::testing::TestWithParam<const char*> {};

TEST_P(Parity, WeightUpdatesMatchPyTorch) {
  const std::string optimizer = GetParam();
  const auto golden = nlohmann::json::parse(read_file(kGolden / "parity.json", 1 << 20));
  const auto& s = golden["settings"];
  testing::TempDir dir("parity");
  TrainerConfig c;
  c.dataset = kGolden / "parity.h5";
  c.init = kGolden / "init.safetensors";
  c.run_dir = dir / "run";
  c.optimizer = parse_optimizer(optimizer, "optimizer");
  c.learning_rate = s["lr"][optimizer].get<double>();
  c.lr_step_epochs = s["lr_step"].get<int>();
  c.lr_gamma = s["lr_gamma"].get<double>();
  c.batch_size = s["batch"].get<int>();
  c.steps = s["steps"].get<int>();
  c.dropout = 0.0;
  c.shuffle = false;
  c.log_every_steps = 1;
  c.threads = 1;
  c.precision = nn::TrainingPrecision::F32;  // PyTorch's float32 arithmetic
  TrainerHooks hooks;
  hooks.progress = nullptr;
  hooks.message = [](const std::string&) {};
  Trainer trainer(c, hooks);
  // The golden run spans two epochs with a short last batch and a mixed-target batch.
  ASSERT_EQ(trainer.order().steps_per_epoch(), 3u);
  ASSERT_EQ(trainer.total_steps(), 6);
  trainer.run();

  const nn::Model init = nn::load_model(c.init, {.input_size = 64});
  const nn::Model ours = nn::load_model(c.run_dir / "last.safetensors");
  const auto theirs = nn::safetensors::Reader::open(kGolden / (optimizer + ".safetensors"));
  double worst = 0;
  for (std::size_t t = 0; t < init.weights.tensor_count(); ++t) {
    const nn::Tensor& w0 = init.weights.tensors()[t];
    const nn::Tensor& w = ours.weights.tensors()[t];
    const std::vector<float> wt = theirs.read_f32(w0.name);
    ASSERT_EQ(wt.size(), w0.size()) << w0.name;
    double diff = 0, norm = 0;
    for (std::size_t i = 0; i < w0.size(); ++i) {
      const double ours_update = double(w.values[i]) - w0.values[i];
      const double torch_update = double(wt[i]) - w0.values[i];
      diff += (ours_update - torch_update) * (ours_update - torch_update);
      norm += torch_update * torch_update;
    }
    // Every tensor moved (else the comparison would say little) and moved as torch's did.
    ASSERT_GT(norm, 0.0) << w0.name << " did not change in torch's run";
    const double rel = std::sqrt(diff / norm);
    EXPECT_LE(rel, 1e-3) << w0.name;
    worst = std::max(worst, rel);
  }
  RecordProperty("largest_relative_error", std::to_string(worst));

  // The per-step training losses agree too (the log has one row a step).
  const auto losses = logged_train_losses(c.run_dir / "log.csv");
  const auto& expected = golden["losses"][optimizer];
  ASSERT_EQ(losses.size(), expected.size());
  for (std::size_t i = 0; i < losses.size(); ++i) {
    EXPECT_NEAR(losses[i], expected[i].get<double>(), 1e-5 * expected[i].get<double>())
        << "step " << i + 1;
  }
}

INSTANTIATE_TEST_SUITE_P(SgdAndAdam, Parity, ::testing::Values("sgd", "adam"));

}  // namespace
}  // namespace seegrasp::train
