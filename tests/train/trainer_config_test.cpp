#include "seegrasp/train/trainer_config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "seegrasp/core/error.hpp"

namespace seegrasp::train {
namespace {

TrainerConfig valid() {
  TrainerConfig c = TrainerConfig::for_preset("quick");
  c.dataset = "D.h5";
  c.run_dir = "RUN";
  return c;
}

// Expects validate() to throw ConfigError whose message names `field`.
void expect_refused(const std::function<void(TrainerConfig&)>& edit, const std::string& field) {
  TrainerConfig c = valid();
  edit(c);
  try {
    c.validate();
    FAIL() << "accepted a bad " << field;
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("trainer." + field), std::string::npos) << e.what();
  }
}

TEST(TrainerConfig, PresetsValidate) {
  EXPECT_NO_THROW(valid().validate());
  TrainerConfig paper = TrainerConfig::for_preset("paper");
  paper.dataset = "D.h5";
  paper.run_dir = "RUN";
  EXPECT_NO_THROW(paper.validate());
  // The paper's recipe (§4.4): Adam, 1e-4, halved, batch 256.
  EXPECT_EQ(paper.optimizer, OptimizerKind::Adam);
  EXPECT_DOUBLE_EQ(paper.learning_rate, 1e-4);
  EXPECT_DOUBLE_EQ(paper.lr_gamma, 0.5);
  EXPECT_EQ(paper.batch_size, 256);
  EXPECT_THROW(TrainerConfig::for_preset("huge"), ConfigError);
}

TEST(TrainerConfig, RefusesEachBadFieldByName) {
  expect_refused([](TrainerConfig& c) { c.dataset.clear(); }, "dataset");
  expect_refused([](TrainerConfig& c) { c.run_dir.clear(); }, "run_dir");
  expect_refused([](TrainerConfig& c) { c.preset = "large"; }, "preset");
  expect_refused([](TrainerConfig& c) { c.learning_rate = 0; }, "learning_rate");
  expect_refused([](TrainerConfig& c) { c.learning_rate = NAN; }, "learning_rate");
  expect_refused([](TrainerConfig& c) { c.lr_step_epochs = 0; }, "lr_step_epochs");
  expect_refused([](TrainerConfig& c) { c.lr_gamma = 1.5; }, "lr_gamma");
  expect_refused([](TrainerConfig& c) { c.lr_gamma = 0; }, "lr_gamma");
  expect_refused([](TrainerConfig& c) { c.batch_size = 0; }, "batch_size");
  expect_refused([](TrainerConfig& c) { c.dropout = 1.0; }, "dropout");
  expect_refused([](TrainerConfig& c) { c.steps = -1; }, "steps");
  expect_refused([](TrainerConfig& c) { c.epochs = 0; }, "epochs");
  expect_refused([](TrainerConfig& c) { c.threads = -1; }, "threads");
  expect_refused([](TrainerConfig& c) { c.checkpoint_every_steps = -2; }, "checkpoint_every_steps");
  expect_refused([](TrainerConfig& c) { c.validate_every_steps = -1; }, "validate_every_steps");
  expect_refused([](TrainerConfig& c) { c.log_every_steps = 0; }, "log_every_steps");
  expect_refused([](TrainerConfig& c) { c.prefetch_batches = 0; }, "prefetch_batches");
  expect_refused([](TrainerConfig& c) { c.stop_after_steps = -1; }, "stop_after_steps");
}

TEST(TrainerConfig, StepsReplaceEpochs) {
  TrainerConfig c = valid();
  c.epochs = 0;
  c.steps = 10;
  EXPECT_NO_THROW(c.validate());
}

TEST(TrainerConfig, JsonRoundTrips) {
  TrainerConfig c = valid();
  c.init = "weights/alexnet.safetensors";
  c.optimizer = OptimizerKind::Sgd;
  c.learning_rate = 0.1 + 1e-17;
  c.seed = 0xfedcba9876543210ULL;
  c.shuffle = false;
  c.steps = 123;
  const TrainerConfig back = config_from_json(config_to_json(c), "config.json");
  EXPECT_EQ(config_to_json(back), config_to_json(c));
  EXPECT_EQ(back.seed, c.seed);
  EXPECT_EQ(back.learning_rate, c.learning_rate);
  EXPECT_TRUE(result_differences(c, back).empty());
  EXPECT_THROW(config_from_json("{\"dataset\": 3}", "config.json"), FormatError);
  EXPECT_THROW(config_from_json("not json", "config.json"), FormatError);
}

TEST(TrainerConfig, PrecisionIsAResultFieldAndRunFoldersWithoutItTrainedInFp32) {
  TrainerConfig a = valid();
  a.precision = nn::TrainingPrecision::F32;
  EXPECT_EQ(TrainerConfig{}.precision, nn::fastest_training_precision());
  TrainerConfig b = a;
  b.precision = nn::TrainingPrecision::Bf16;
  const auto d = result_differences(a, b);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].find("precision: fp32 in the run folder, bf16 now"), std::string::npos) << d[0];
  EXPECT_EQ(config_from_json(config_to_json(b), "config.json").precision,
            nn::TrainingPrecision::Bf16);
  // A config.json from before the option: fp32, as every run then was.
  auto old = nlohmann::json::parse(config_to_json(b));
  old.erase("precision");
  EXPECT_EQ(config_from_json(old.dump(), "config.json").precision, nn::TrainingPrecision::F32);
  old["precision"] = "fp16";
  EXPECT_THROW(config_from_json(old.dump(), "config.json"), FormatError);
  if (!nn::training_precision_supported(nn::TrainingPrecision::Bf16)) {
    EXPECT_THROW(b.validate(), ConfigError);
  }
}

TEST(TrainerConfig, ResultDifferencesNameTheFieldsAndIgnoreControlFields) {
  const TrainerConfig a = valid();
  TrainerConfig b = a;
  b.threads = 7;
  b.epochs = 99;
  b.checkpoint_every_steps = 1;
  b.resume = true;
  b.run_dir = "elsewhere";
  EXPECT_TRUE(result_differences(a, b).empty());
  b.batch_size = a.batch_size + 1;
  b.seed = 9;
  const auto d = result_differences(a, b);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NE(d[0].find("batch_size"), std::string::npos) << d[0];
  EXPECT_NE(d[1].find("seed"), std::string::npos) << d[1];
}

}  // namespace
}  // namespace seegrasp::train
