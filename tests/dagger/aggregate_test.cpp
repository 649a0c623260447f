// The aggregate dataset: the previous file's demonstrations byte for byte with their split, the
// round's demonstrations after them, the round recorded in env_args, written atomically.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "dagger_fixture.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dagger/aggregate_dataset.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/dataset/writer.hpp"

namespace seegrasp::dagger {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// Demo `demo` of `reader`, read back whole.
dataset::Demo read_demo(const dataset::Reader& reader, std::uint32_t demo) {
  const dataset::DemoInfo& info = reader.demo(demo);
  const std::size_t bytes = reader.image_format().bytes();
  dataset::Demo d;
  d.num_samples = info.num_samples;
  d.ball_radius = info.ball_radius;
  std::vector<dataset::SampleRef> refs;
  for (std::uint32_t k = 0; k < info.num_samples; ++k) refs.push_back({demo, k});
  d.current_images.resize(refs.size() * bytes);
  d.actions.resize(refs.size() * 4);
  reader.read_samples(refs, d.current_images, d.actions);
  d.target_image.resize(bytes);
  reader.read_target_image(demo, d.target_image);
  d.states = reader.read_states(demo);
  return d;
}

void expect_same_demo(const dataset::Demo& a, const dataset::Demo& b) {
  EXPECT_EQ(a.num_samples, b.num_samples);
  EXPECT_EQ(a.ball_radius, b.ball_radius);
  EXPECT_EQ(a.current_images, b.current_images);
  EXPECT_EQ(a.target_image, b.target_image);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.states.joint_positions, b.states.joint_positions);
  EXPECT_EQ(a.states.camera_pose, b.states.camera_pose);
  EXPECT_EQ(a.states.command, b.states.command);
  EXPECT_EQ(a.states.time, b.states.time);
}

TEST(AggregateDataset, KeepsThePreviousDemosAndSplitThenAppendsTheRound) {
  TempDir dir("aggregate");
  const fs::path d0 = dir / "d0.h5", d1 = dir / "d1.h5", d2 = dir / "d2.h5";
  testing::write_small_dataset(d0);
  const dataset::Reader r0(d0);
  const std::size_t n = r0.demos().size();
  ASSERT_GE(n, 3u);
  {
    AggregateDataset a(
        d0, d1,
        {.round_record = R"({"round": 1, "beta": 0.5})", .valid_fraction = 0.5, .split_seed = 9});
    EXPECT_EQ(a.first_new_demo(), n);
    EXPECT_FALSE(a.shared_target().empty());
    // The round's demonstrations: copies of two old ones, labels changed so they can be told.
    for (std::uint32_t i : {0u, 1u}) {
      dataset::Demo d = read_demo(r0, i);
      for (float& x : d.actions) x = 0.25f;
      a.add(std::move(d));
    }
    EXPECT_FALSE(fs::exists(d1));  // nothing under the final name before finish()
    a.finish();
  }
  const dataset::Reader r1(d1);
  ASSERT_EQ(r1.demos().size(), n + 2);
  for (std::uint32_t i = 0; i < n; ++i) expect_same_demo(read_demo(r1, i), read_demo(r0, i));
  for (std::uint32_t i = 0; i < 2; ++i) {
    const auto labels = r1.actions(static_cast<std::uint32_t>(n + i));
    for (float x : labels) EXPECT_EQ(x, 0.25f);
  }
  // The old split stays; one of the two new demos (round(0.5 * 2)) joins mask/valid.
  std::vector<std::uint32_t> valid = r1.split("valid");
  std::vector<std::uint32_t> old_valid, new_valid;
  for (std::uint32_t v : valid) (v < n ? old_valid : new_valid).push_back(v);
  EXPECT_EQ(old_valid, r0.split("valid"));
  EXPECT_EQ(new_valid.size(), 1u);
  EXPECT_EQ(r1.split("train").size() + valid.size(), n + 2);

  const nlohmann::json env = nlohmann::json::parse(r1.env_args());
  const nlohmann::json original = nlohmann::json::parse(r0.env_args());
  for (const auto& [key, value] : original.items()) EXPECT_EQ(env.at(key), value) << key;
  ASSERT_EQ(env["dagger"]["rounds"].size(), 1u);
  EXPECT_EQ(env["dagger"]["rounds"][0]["round"], 1);
  EXPECT_EQ(env["dagger"]["rounds"][0]["first_demo"], n);

  // A second round appends a second record.
  {
    AggregateDataset a(d1, d2, {.round_record = R"({"round": 2})"});
    a.add(read_demo(r0, 2));
    a.finish();
  }
  const dataset::Reader r2(d2);
  const std::vector<std::string> rounds = recorded_rounds(r2.env_args(), r2.name());
  ASSERT_EQ(rounds.size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(rounds[1])["first_demo"], n + 2);
  EXPECT_TRUE(recorded_rounds(r0.env_args(), r0.name()).empty());
}

TEST(AggregateDataset, LeavesNothingWithoutFinishOrWithoutNewDemos) {
  TempDir dir("aggregate-none");
  const fs::path d0 = dir / "d0.h5", d1 = dir / "d1.h5";
  testing::write_small_dataset(d0);
  { AggregateDataset a(d0, d1, {}); }
  EXPECT_FALSE(fs::exists(d1));
  {
    AggregateDataset a(d0, d1, {});
    EXPECT_THROW(a.finish(), Error);
  }
  EXPECT_FALSE(fs::exists(d1));
  for (const auto& e : fs::directory_iterator(dir / "")) {
    EXPECT_EQ(e.path().filename().string().find("d1.h5.tmp"), std::string::npos) << e.path();
  }
}

TEST(AggregateDataset, RefusesAPreviousFileWhoseConfigurationIsNotAJsonObject) {
  TempDir dir("aggregate-env");
  const fs::path d0 = dir / "d0.h5", odd = dir / "odd.h5", d1 = dir / "d1.h5";
  testing::write_small_dataset(d0);
  const dataset::Reader r0(d0);
  dataset::WriterConfig wc;
  wc.image = r0.image_format();
  wc.action_min.assign(r0.action_min().begin(), r0.action_min().end());
  wc.action_max.assign(r0.action_max().begin(), r0.action_max().end());
  wc.env_args = "made by hand";
  {
    dataset::Writer w(odd, wc);
    w.add_demo(0, read_demo(r0, 0));
    w.finish();
  }
  try {
    AggregateDataset a(odd, d1, {});
    FAIL() << "accepted env_args that are not JSON";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("env_args is not JSON"), std::string::npos) << e.what();
  }
  EXPECT_THROW(AggregateDataset(d0, d1, {.round_record = "[1]"}), FormatError);
  EXPECT_THROW(AggregateDataset(d0, d1, {.valid_fraction = 1.0}), ConfigError);
}

}  // namespace
}  // namespace seegrasp::dagger
