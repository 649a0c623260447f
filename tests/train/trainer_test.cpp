#include "seegrasp/train/trainer.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/warning.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/dataset/sample_index.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/train/training_log.hpp"
#include "train_fixture.hpp"

namespace seegrasp::train {
namespace {

namespace fs = std::filesystem;
using testing::bytes_of;
using testing::TempDir;
using testing::tiny_config;

TrainerHooks quiet() {
  TrainerHooks h;
  h.progress = nullptr;
  h.message = [](const std::string&) {};
  return h;
}

std::vector<std::string> lines_of(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// The first `columns` cells of every line (the deterministic ones: no rates, no times).
std::vector<std::string> leading_cells(const fs::path& path, int columns) {
  std::vector<std::string> out;
  for (const auto& line : lines_of(path)) {
    std::size_t pos = 0;
    for (int c = 0; c < columns && pos != std::string::npos; ++c) {
      pos = line.find(',', pos + 1);
    }
    out.push_back(line.substr(0, pos));
  }
  return out;
}

class TrainerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::write_tiny_dataset(dataset_);
    testing::write_tiny_model(init_);
  }
  TempDir dir_{"trainer"};
  fs::path dataset_ = dir_ / "tiny.h5";
  fs::path init_ = dir_ / "init.safetensors";
};

TEST_F(TrainerTest, WritesTheRunFolderWithModelsReadyForTheController) {
  TrainerConfig c = tiny_config(dataset_, init_, dir_ / "run");
  Trainer trainer(c, quiet());
  const std::int64_t spe = std::int64_t(trainer.order().steps_per_epoch());
  ASSERT_EQ(trainer.total_steps(), 2 * spe);
  const TrainingSummary s = trainer.run();
  EXPECT_EQ(s.steps, 2 * spe);
  EXPECT_FALSE(s.stopped_early);
  EXPECT_TRUE(std::isfinite(s.best_valid_loss));

  const auto config = nlohmann::json::parse(bytes_of(dir_ / "run/config.json"));
  EXPECT_EQ(config["config"]["batch_size"], 4);
  EXPECT_EQ(config["architecture"]["input_size"], 64);
  EXPECT_EQ(config["steps_per_epoch"], spe);

  // log.csv: the header, one row a step (log_every_steps 1), validation in the epoch-end rows.
  const auto log = lines_of(dir_ / "run/log.csv");
  ASSERT_EQ(log.size(), std::size_t(1 + 2 * spe));
  EXPECT_EQ(log[0], log_header());
  EXPECT_EQ(log[1].rfind("1,", 0), 0u) << log[1];
  const auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) out.push_back(cell);
    return out;
  };
  EXPECT_TRUE(cells(log[1])[4].empty());                       // no validation after step 1
  EXPECT_FALSE(cells(log[std::size_t(spe)])[4].empty());       // after epoch 1
  EXPECT_FALSE(cells(log[std::size_t(2 * spe)])[4].empty());   // after epoch 2
  EXPECT_EQ(cells(log[std::size_t(spe) + 1])[2], "0.0005");    // halved per epoch (lr-step 1)

  // Both model files: the architecture, the dataset's label normalisation, the run's fields.
  const dataset::Reader reader(dataset_);
  for (const char* name : {"model.safetensors", "last.safetensors"}) {
    const nn::Model m = nn::load_model(dir_ / "run" / name);
    EXPECT_EQ(m.architecture, trainer.model().architecture) << name;
    ASSERT_TRUE(m.label_normalization.has_value()) << name;
    EXPECT_EQ(m.label_normalization->action_min, reader.action_min());
    EXPECT_EQ(m.label_normalization->action_max, reader.action_max());
    EXPECT_EQ(m.extra_metadata.count("trainer_config"), 1u);
    // What the dataset's env_args say it was made for.
    ASSERT_TRUE(m.setup.has_value()) << name;
    EXPECT_EQ(m.setup->gripper_max_width, 0.08);
    EXPECT_EQ(m.setup->camera_fov_deg_min, 70.0);
    EXPECT_EQ(m.setup->camera_fov_deg_max, 70.0);
    EXPECT_EQ(m.setup->target_radius_fraction, 0.25);
  }
  const nn::Model last = nn::load_model(dir_ / "run/last.safetensors");
  EXPECT_EQ(last.extra_metadata.at("trainer_step"), std::to_string(2 * spe));
  const nn::Model best = nn::load_model(dir_ / "run/model.safetensors");
  EXPECT_EQ(best.extra_metadata.at("trainer_step"), std::to_string(s.best_step));
  EXPECT_TRUE(fs::exists(dir_ / "run/checkpoint.safetensors"));
}

// The setup comes from the dataset's env_args: a FOV range as drawn, none from another writer
// (with a warning), and a partial or invalid one refused before training.
TEST_F(TrainerTest, TheModelRecordsTheSetupTheDatasetsEnvArgsDescribe) {
  const auto train_on = [&](const std::string& env_args, const std::string& tag) {
    const fs::path data = dir_ / (tag + ".h5");
    testing::write_tiny_dataset(data, {.env_args = env_args});
    TrainerConfig c = tiny_config(data, init_, dir_ / tag);
    c.steps = 1;
    Trainer(c, quiet()).run();
    return nn::load_model(dir_ / tag / "model.safetensors");
  };
  const nn::Model drawn = train_on(
      R"({"gripper_max_width_m": 0.1, "fov_range_deg": [60, 140],
          "world": {"camera": {"fov_deg": 70}, "target": {"radius_fraction": 0.2}}})", "range");
  ASSERT_TRUE(drawn.setup.has_value());
  EXPECT_EQ(drawn.setup->camera_fov_deg_min, 60.0);
  EXPECT_EQ(drawn.setup->camera_fov_deg_max, 140.0);
  EXPECT_EQ(drawn.setup->gripper_max_width, 0.1);
  EXPECT_FALSE(drawn.setup->per_camera_target());
  const nn::Model per_camera = train_on(
      R"({"gripper_max_width_m": 0.1, "fov_range_deg": [60, 140], "per_camera_target": true,
          "world": {"camera": {"fov_deg": 75}, "target": {"radius_fraction": 0.2}}})", "camera");
  ASSERT_TRUE(per_camera.setup.has_value());
  EXPECT_EQ(per_camera.setup->target_reference_fov_deg, 75.0) << "the disc's own camera";
  const nn::Model bracket = train_on(
      R"({"gripper_max_width_m": 0.08, "bracket_reach_m": 0.095, "size_classes": 2,
          "object": {"radius_min_m": 0.025, "radius_max_m": 0.035},
          "world": {"camera": {"fov_deg": 70}, "target": {"radius_fraction": 0.2}}})", "bracket");
  ASSERT_TRUE(bracket.setup.has_value());
  EXPECT_EQ(bracket.setup->bracket_reach, 0.095);
  EXPECT_EQ(bracket.setup->size_classes, 2);
  EXPECT_EQ(bracket.setup->size_min, 0.025);
  EXPECT_EQ(bracket.setup->size_max, 0.035);
  EXPECT_FALSE(drawn.setup->bracket()) << "a dataset without a bracket: a per-object mount";

  std::vector<std::string> warnings;
  const WarningHandler previous =
      set_warning_handler([&](const std::string& m) { warnings.push_back(m); });
  const nn::Model foreign = train_on(R"({"robomimic": true})", "foreign");
  set_warning_handler(previous);
  EXPECT_FALSE(foreign.setup.has_value());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("records no setup"), std::string::npos) << warnings[0];

  for (const char* bad : {R"({"gripper_max_width_m": 0.08})",
                          R"({"gripper_max_width_m": 0.1, "per_camera_target": "yes",
                              "world": {"camera": {"fov_deg": 70},
                              "target": {"radius_fraction": 0.2}}})",
                          R"({"gripper_max_width_m": -1, "world": {"camera": {"fov_deg": 70},
                              "target": {"radius_fraction": 0.2}}})"}) {
    const fs::path data = dir_ / "bad.h5";
    testing::write_tiny_dataset(data, {.env_args = bad});
    fs::remove_all(dir_ / "bad");
    EXPECT_THROW(Trainer(tiny_config(data, init_, dir_ / "bad"), quiet()).run(), FormatError)
        << bad;
  }
}

TEST_F(TrainerTest, NoShuffleTakesBatchesInSampleIndexOrder) {
  TrainerConfig c = tiny_config(dataset_, init_, dir_ / "run");
  c.shuffle = false;
  std::vector<dataset::SampleRef> seen;
  std::vector<std::uint64_t> firsts;
  TrainerHooks hooks = quiet();
  hooks.on_batch = [&](const LoadedBatch& b) {
    seen.insert(seen.end(), b.refs.begin(), b.refs.end());
    EXPECT_EQ(b.first, 0u);
    EXPECT_EQ(b.size(), b.global_size);
  };
  Trainer(c, hooks).run();
  const dataset::Reader reader(dataset_);
  std::vector<dataset::SampleRef> expected = dataset::SampleIndex(reader, "train").all();
  const std::size_t n = expected.size();
  expected.insert(expected.end(), expected.begin(), expected.end());  // two epochs
  ASSERT_EQ(seen.size(), 2 * n);
  EXPECT_TRUE(seen == expected);
}

TEST_F(TrainerTest, ShuffledEpochsVisitEverySampleOnceInAnotherOrder) {
  TrainerConfig c = tiny_config(dataset_, init_, dir_ / "run");
  std::vector<dataset::SampleRef> seen;
  TrainerHooks hooks = quiet();
  hooks.on_batch = [&](const LoadedBatch& b) {
    seen.insert(seen.end(), b.refs.begin(), b.refs.end());
  };
  Trainer(c, hooks).run();
  const dataset::Reader reader(dataset_);
  const auto all = dataset::SampleIndex(reader, "train").all();
  ASSERT_EQ(seen.size(), 2 * all.size());
  const auto key = [](const dataset::SampleRef& r) {
    return (std::uint64_t(r.demo) << 32) | r.index;
  };
  for (int e = 0; e < 2; ++e) {
    std::vector<dataset::SampleRef> epoch(seen.begin() + e * all.size(),
                                          seen.begin() + (e + 1) * all.size());
    EXPECT_FALSE(epoch == all) << "epoch " << e << " is in file order";
    std::sort(epoch.begin(), epoch.end(), [&](auto& a, auto& b) { return key(a) < key(b); });
    auto sorted = all;
    std::sort(sorted.begin(), sorted.end(), [&](auto& a, auto& b) { return key(a) < key(b); });
    EXPECT_TRUE(epoch == sorted) << "epoch " << e;
  }
}

TEST_F(TrainerTest, InterruptedAndResumedRunEndsBitIdentical) {
  // Shuffled, with dropout and the per-epoch schedule, so every piece of state matters.
  TrainerConfig straight = tiny_config(dataset_, init_, dir_ / "straight");
  straight.dropout = 0.25;
  straight.threads = 1;
  const TrainingSummary a = Trainer(straight, quiet()).run();

  TrainerConfig broken = straight;
  broken.run_dir = dir_ / "broken";
  broken.stop_after_steps = 7;  // checkpoints at 3 and 6: step 7 is lost and redone
  broken.threads = 1;
  const TrainingSummary stopped = Trainer(broken, quiet()).run();
  EXPECT_TRUE(stopped.stopped_early);
  EXPECT_FALSE(fs::exists(broken.run_dir / "last.safetensors"));

  TrainerConfig resumed = broken;
  resumed.stop_after_steps = 0;
  resumed.resume = true;
  std::vector<std::string> notes;
  TrainerHooks hooks = quiet();
  hooks.message = [&](const std::string& m) { notes.push_back(m); };
  Trainer trainer(resumed, hooks);
  EXPECT_EQ(trainer.step(), 6);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("from its checkpoint at step 6"), std::string::npos) << notes[0];
  const TrainingSummary b = trainer.run();
  EXPECT_EQ(b.start_step, 6);
  EXPECT_EQ(b.steps, a.steps);
  EXPECT_EQ(b.best_step, a.best_step);
  EXPECT_EQ(b.best_valid_loss, a.best_valid_loss);

  EXPECT_TRUE(bytes_of(straight.run_dir / "last.safetensors") ==
              bytes_of(resumed.run_dir / "last.safetensors"));
  EXPECT_TRUE(bytes_of(straight.run_dir / "model.safetensors") ==
              bytes_of(resumed.run_dir / "model.safetensors"));
  // The log reads as one run: the same steps, epochs, rates and losses (rates and times aside).
  EXPECT_EQ(leading_cells(straight.run_dir / "log.csv", 10),
            leading_cells(resumed.run_dir / "log.csv", 10));
  // And the run differs from one with another seed (the comparison can fail).
  TrainerConfig other = straight;
  other.run_dir = dir_ / "other";
  other.seed = 1;
  Trainer(other, quiet()).run();
  EXPECT_FALSE(bytes_of(straight.run_dir / "last.safetensors") ==
               bytes_of(other.run_dir / "last.safetensors"));
}

TEST_F(TrainerTest, TheThreadCountDoesNotChangeTheResult) {
  // Short: with OpenMP's spinning barriers two threads crawl on a loaded 2-core machine.
  TrainerConfig one = tiny_config(dataset_, init_, dir_ / "one");
  one.steps = 3;
  one.dropout = 0.25;
  TrainerConfig two = one;
  two.run_dir = dir_ / "two";
  two.threads = 2;
  Trainer(one, quiet()).run();
  Trainer(two, quiet()).run();
  EXPECT_TRUE(bytes_of(one.run_dir / "last.safetensors") ==
              bytes_of(two.run_dir / "last.safetensors"));
}

// bf16 mixed precision through the trainer: the run records it (config.json, the models'
// metadata), learns, gives the same bits for any thread count, and validates in float32.
TEST_F(TrainerTest, Bf16RunRecordsItsPrecisionLearnsAndIgnoresTheThreadCount) {
  if (!nn::training_precision_supported(nn::TrainingPrecision::Bf16)) {
    GTEST_SKIP() << "no AVX-512 BF16";
  }
  TrainerConfig one = tiny_config(dataset_, init_, dir_ / "bf16_one");
  one.precision = nn::TrainingPrecision::Bf16;
  one.steps = 4;
  one.validate_every_steps = 1;
  TrainerConfig two = one;
  two.run_dir = dir_ / "bf16_two";
  two.threads = 2;
  const TrainingSummary s = Trainer(one, quiet()).run();
  Trainer(two, quiet()).run();
  EXPECT_TRUE(bytes_of(one.run_dir / "last.safetensors") ==
              bytes_of(two.run_dir / "last.safetensors"));
  const auto config = nlohmann::json::parse(bytes_of(one.run_dir / "config.json"));
  EXPECT_EQ(config["config"]["precision"], "bf16");
  const nn::Model m = nn::load_model(one.run_dir / "last.safetensors");
  EXPECT_EQ(m.extra_metadata.at("trainer_precision"), "bf16");
  EXPECT_NE(m.extra_metadata.at("trainer_config").find("\"precision\":\"bf16\""),
            std::string::npos);
  // Learning: the best validation loss is below the first step's (log.csv's valid_loss column).
  const auto log = lines_of(one.run_dir / "log.csv");
  std::stringstream row(log[1]);
  std::string cell;
  for (int column = 0; column <= 4; ++column) std::getline(row, cell, ',');
  EXPECT_LT(s.best_valid_loss, std::stod(cell)) << log[1];
  // Resuming it in fp32 is another run: refused, naming the field.
  TrainerConfig other = one;
  other.precision = nn::TrainingPrecision::F32;
  other.resume = true;
  try {
    Trainer(other, quiet()).run();
    ADD_FAILURE() << "resumed a bf16 run in fp32";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("precision"), std::string::npos) << e.what();
  }
}

TEST_F(TrainerTest, ResumeWithoutACheckpointStartsFromTheBeginningAndSaysSo) {
  TrainerConfig straight = tiny_config(dataset_, init_, dir_ / "straight");
  Trainer(straight, quiet()).run();

  TrainerConfig early = straight;
  early.run_dir = dir_ / "early";
  early.checkpoint_every_steps = 0;  // the first checkpoint would come at the epoch's end
  early.stop_after_steps = 2;
  Trainer(early, quiet()).run();
  ASSERT_TRUE(fs::exists(early.run_dir / "config.json"));
  ASSERT_FALSE(fs::exists(early.run_dir / "checkpoint.safetensors"));

  early.stop_after_steps = 0;
  early.resume = true;
  std::vector<std::string> notes;
  TrainerHooks hooks = quiet();
  hooks.message = [&](const std::string& m) { notes.push_back(m); };
  Trainer trainer(early, hooks);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("no checkpoint"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("starting from the beginning"), std::string::npos) << notes[0];
  EXPECT_EQ(trainer.step(), 0);
  trainer.run();
  EXPECT_TRUE(bytes_of(straight.run_dir / "last.safetensors") ==
              bytes_of(early.run_dir / "last.safetensors"));
  // Only the rows of the finished run: the two rows of the stopped attempt were dropped.
  EXPECT_EQ(leading_cells(straight.run_dir / "log.csv", 10),
            leading_cells(early.run_dir / "log.csv", 10));
}

TEST_F(TrainerTest, RefusesARunFolderOfAnotherRunOrWithoutResume) {
  TrainerConfig c = tiny_config(dataset_, init_, dir_ / "run");
  c.epochs = 1;
  Trainer(c, quiet()).run();
  try {
    Trainer(c, quiet());
    FAIL() << "started over an existing run";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  TrainerConfig other = c;
  other.resume = true;
  other.batch_size = 5;
  other.learning_rate = 2e-3;
  try {
    Trainer(other, quiet());
    FAIL() << "resumed with another batch size";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("batch_size: 4 in the run folder, 5 now"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("learning_rate"), std::string::npos) << e.what();
  }
  // Another dataset under the same name.
  TrainerConfig same = c;
  same.resume = true;
  EXPECT_NO_THROW(Trainer(same, quiet()));
  testing::write_tiny_dataset(dataset_, {.samples = 8});
  try {
    Trainer(same, quiet());
    FAIL() << "resumed on another dataset";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("other contents"), std::string::npos) << e.what();
  }
  // More epochs than the run had: a control field, so it continues.
  testing::write_tiny_dataset(dataset_);
  same.epochs = 2;
  Trainer more(same, quiet());
  EXPECT_EQ(more.step(), more.total_steps() / 2);
  EXPECT_EQ(more.run().steps, more.total_steps());
}

// The same labels, splits and configuration but every image of a demo inverted: the run's
// fingerprint used to leave images out, and --resume went on on other data.
TEST_F(TrainerTest, ResumeRefusesADatasetWhoseImagesChanged) {
  TrainerConfig c = tiny_config(dataset_, init_, dir_ / "run");
  c.epochs = 1;
  Trainer(c, quiet()).run();
  {
    const hid_t file = H5Fopen(dataset_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t ds = H5Dopen2(file, "/data/demo_0/obs/current_image", H5P_DEFAULT);
    const hid_t space = H5Dget_space(ds);
    std::vector<std::uint8_t> images(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
    ASSERT_GE(H5Dread(ds, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, images.data()), 0);
    for (std::uint8_t& v : images) v = static_cast<std::uint8_t>(255 - v);
    ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, images.data()), 0);
    H5Sclose(space);
    H5Dclose(ds);
    H5Fclose(file);
  }
  c.resume = true;
  try {
    Trainer(c, quiet());
    FAIL() << "resumed on a dataset whose images were inverted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("the same labels, but other images or states"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(TrainerTest, NonFiniteLossStopsTheRunAndKeepsTheLastGoodCheckpoint) {
  TrainerConfig c = tiny_config(dataset_, init_, dir_ / "run");
  c.optimizer = OptimizerKind::Sgd;
  c.learning_rate = 1e30;  // the first step throws the weights far out; the next overflows
  c.checkpoint_every_steps = 1;
  std::string checkpoint_before;
  std::int64_t last_step_seen = 0;
  TrainerHooks hooks = quiet();
  hooks.on_batch = [&](const LoadedBatch& b) {
    last_step_seen = std::int64_t(b.step);
    if (fs::exists(c.run_dir / "checkpoint.safetensors")) {
      checkpoint_before = bytes_of(c.run_dir / "checkpoint.safetensors");
    }
  };
  Trainer trainer(c, hooks);
  try {
    trainer.run();
    FAIL() << "trained through a non-finite loss";
  } catch (const DivergedError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("NaN") != std::string::npos ||
                what.find("infinite") != std::string::npos)
        << what;
    EXPECT_NE(what.find("step " + std::to_string(last_step_seen + 1)), std::string::npos) << what;
    EXPECT_NE(what.find("last good checkpoint"), std::string::npos) << what;
  }
  ASSERT_GE(last_step_seen, 1) << "diverged at the first step: no checkpoint to keep";
  EXPECT_EQ(trainer.step(), last_step_seen);  // the failing step changed nothing
  EXPECT_TRUE(bytes_of(c.run_dir / "checkpoint.safetensors") == checkpoint_before);
  EXPECT_FALSE(fs::exists(c.run_dir / "last.safetensors"));
}

TEST_F(TrainerTest, RefusesADatasetTheNetworkCannotTakeBeforeTraining) {
  // An RGB network on gray images.
  const fs::path rgb = dir_ / "rgb.safetensors";
  testing::write_tiny_model(rgb, testing::tiny_architecture(64, nn::PixelFormat::Rgb));
  TrainerConfig c = tiny_config(dataset_, rgb, dir_ / "run");
  try {
    Trainer(c, quiet());
    FAIL() << "accepted an RGB network for gray images";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("3-channel (rgb) network"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("1-channel (gray) images"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(c.run_dir));
  // Images too small for AlexNet's pools.
  const fs::path small = dir_ / "small.h5";
  testing::write_tiny_dataset(small, {.side = 48});
  c = tiny_config(small, {}, dir_ / "run");
  c.preset = "quick";
  try {
    Trainer(c, quiet());
    FAIL() << "accepted 48-pixel images";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("48x48"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(c.run_dir));
}

TEST_F(TrainerTest, TheInputFollowsTheDataset) {
  // A preset network takes the dataset's size and channels; an init file keeps its own head.
  const fs::path rgb = dir_ / "rgb72.h5";
  testing::write_tiny_dataset(rgb, {.side = 72, .channels = 3, .demos = 3});
  TrainerConfig c = tiny_config(rgb, {}, dir_ / "run");
  c.preset = "quick";
  const Trainer quick(c, quiet());
  EXPECT_EQ(quick.model().architecture.input_size, 72);
  EXPECT_EQ(quick.model().architecture.pixel_format, nn::PixelFormat::Rgb);
  EXPECT_EQ(quick.model().architecture.head_hidden, nn::Architecture::quick().head_hidden);
  c = tiny_config(dataset_, init_, dir_ / "run");
  const Trainer tiny(c, quiet());
  EXPECT_EQ(tiny.model().architecture.head_hidden, std::vector<int>{16});
}

// Overwrites the stored (compressed) bytes of one image chunk of /data/demo_<demo>.
void corrupt_chunk(const fs::path& file, std::uint32_t demo, hsize_t sample) {
  haddr_t address = 0;
  hsize_t size = 0;
  {
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const std::string name = "/data/demo_" + std::to_string(demo) + "/obs/current_image";
    const hid_t ds = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
    ASSERT_GE(ds, 0);
    const hsize_t offset[4] = {sample, 0, 0, 0};
    unsigned filter = 0;
    ASSERT_GE(H5Dget_chunk_info_by_coord(ds, offset, &filter, &address, &size), 0);
    H5Dclose(ds);
    H5Fclose(f);
  }
  ASSERT_GT(size, 8u);
  std::fstream out(file, std::ios::in | std::ios::out | std::ios::binary);
  out.seekp(std::streamoff(address));
  const std::string junk(std::size_t(size), '\x5a');
  out.write(junk.data(), std::streamsize(junk.size()));
}

TEST_F(TrainerTest, ACorruptChunkIsAnErrorNamingTheDemo) {
  std::uint32_t victim = 0;
  {
    const dataset::Reader reader(dataset_);
    victim = reader.split("train").back();
  }
  corrupt_chunk(dataset_, victim, 1);
  TrainerConfig c = tiny_config(dataset_, init_, dir_ / "run");
  c.shuffle = false;
  try {
    Trainer(c, quiet()).run();
    FAIL() << "trained on a corrupt chunk";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("demo_" + std::to_string(victim)), std::string::npos)
        << e.what();
  }
}

TEST_F(TrainerTest, SlicesOfAGlobalBatchSumToItsGradient) {
  // The data-parallel seam: two ranks' shares, summed, are the one-process gradient.
  TrainerConfig c = tiny_config(dataset_, init_, dir_ / "run");
  c.batch_size = 9;
  Trainer trainer(c, quiet());
  const dataset::Reader reader(dataset_);
  const dataset::SampleIndex index(reader, "train");
  const TargetImages targets(reader, index.demos());
  SampleOrder order(index.size(), c.batch_size, true, c.seed);
  const auto plan = [&](std::uint64_t first, std::uint64_t count) {
    return [&, first, count](std::uint64_t, LoadedBatch& b) {
      std::vector<std::uint64_t> positions;
      order.batch_positions(0, first, count, positions);
      b.refs.clear();
      for (const auto p : positions) b.refs.push_back(index[p]);
      b.step = 0;
      b.first = first;
      b.global_size = 9;
    };
  };
  nn::Gradients whole(trainer.model().architecture), part(trainer.model().architecture),
      sum(trainer.model().architecture);
  double loss_whole = 0, loss_sum = 0;
  {
    BatchLoader loader(reader, targets, 1, plan(0, 9), 2);
    loss_whole = trainer.compute_gradient(loader.next(), whole);
  }
  for (const auto& [first, count] : {std::pair{0u, 4u}, std::pair{4u, 5u}}) {
    BatchLoader loader(reader, targets, 1, plan(first, count), 2);
    loss_sum += trainer.compute_gradient(loader.next(), part);
    sum.add(part);
  }
  EXPECT_NEAR(loss_sum, loss_whole, 1e-6 * loss_whole);
  for (std::size_t t = 0; t < whole.tensor_count(); ++t) {
    double diff = 0, norm = 0;
    const auto& a = whole.tensors()[t];
    const auto& b = sum.tensors()[t];
    for (std::size_t i = 0; i < a.size(); ++i) {
      diff += std::pow(double(a.values[i]) - b.values[i], 2);
      norm += std::pow(double(a.values[i]), 2);
    }
    EXPECT_LE(std::sqrt(diff), 1e-5 * std::sqrt(norm) + 1e-12) << a.name;
  }
  // compute_gradient did not touch the weights.
  EXPECT_EQ(trainer.step(), 0);
}

}  // namespace
}  // namespace seegrasp::train
