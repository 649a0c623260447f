#include "seegrasp/expert/dataset_generation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "expert_test_util.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/expert/demo_generator.hpp"

namespace seegrasp::expert {
namespace {

using test::panda;
using test::scratch_path;

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

GenerationOptions options(std::uint64_t pairs, int threads, std::uint64_t seed = 1) {
  GenerationOptions o;
  o.pairs = pairs;
  o.threads = threads;
  o.seed = seed;
  o.robot = &panda();
  return o;
}

class DatasetGeneration : public ::testing::Test {
 protected:
  static void TearDownTestSuite() { test::remove_scratch(); }
};

// The worst label difference (fraction of each label's range, which is 1 for normalised labels)
// between samples of different demonstrations whose relative poses, in radius-scaled coordinates,
// lie within `tolerance` of each other; and how many such pairs there were.
struct Invariant {
  double worst = 0.0;
  double worst_distance = 0.0;  // scaled distance to the goal where it occurred, m
  std::size_t pairs = 0;
  std::size_t pairs_away_from_goal = 0;  // both samples more than 2 cm (scaled) from the goal
};

Invariant measure_invariant(const std::filesystem::path& path, const GeneratorConfig& c,
                            double tolerance) {
  const dataset::Reader reader(path);
  struct Sample {
    Eigen::Vector3d pose;  // scaled relative pose, m at the reference radius
    std::array<float, 4> label;
    std::uint32_t demo;
  };
  std::vector<Sample> samples;
  for (const dataset::DemoInfo& info : reader.demos()) {
    const dataset::DemoStates s = reader.read_states(info.demo);
    const std::span<const float> a = reader.actions(info.demo);
    const double scale = c.field.reference_radius / info.ball_radius;
    for (std::size_t k = 0; k < info.num_samples; ++k) {
      const Eigen::Vector3d p = test::camera_p_goal_from_states(
          c, &s.camera_pose[7 * k], &s.ball_position[3 * k], info.ball_radius);
      samples.push_back({scale * p, {a[4 * k], a[4 * k + 1], a[4 * k + 2], a[4 * k + 3]},
                         info.demo});
    }
  }
  Invariant out;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    for (std::size_t j = i + 1; j < samples.size(); ++j) {
      if (samples[i].demo == samples[j].demo) continue;
      if ((samples[i].pose - samples[j].pose).norm() > tolerance) continue;
      ++out.pairs;
      if (std::min(samples[i].pose.norm(), samples[j].pose.norm()) > 0.02) {
        ++out.pairs_away_from_goal;
      }
      for (int k = 0; k < 4; ++k) {
        const double diff = std::abs(samples[i].label[k] - samples[j].label[k]);
        if (diff > out.worst) {
          out.worst = diff;
          out.worst_distance = samples[i].pose.norm();
        }
      }
    }
  }
  return out;
}

TEST_F(DatasetGeneration, TheSameRelativePoseGetsTheSameLabelAcrossDemosAndRadii) {
  // The label invariant, on a generated dataset with ball radii from 2.5 to 4.5 cm: samples of
  // different demonstrations whose radius-scaled relative poses agree within 1 mm have labels
  // within 2% of the label range. Every start lies on the same vertical line, so such pairs
  // exist all along the approach and not only at the goal.
  const GeneratorConfig c = test::vertical_config();
  const auto path = scratch_path("invariant.h5");
  generate_dataset(path, c, options(1200, 2, 21));
  const Invariant inv = measure_invariant(path, c, 0.001);
  RecordProperty("worst_label_difference_percent", std::to_string(100 * inv.worst));
  std::printf("consistent: worst label difference %.2f%% of the range over %zu pairs "
              "(%zu away from the goal), at %.1f mm from the goal\n",
              100 * inv.worst, inv.pairs, inv.pairs_away_from_goal, 1e3 * inv.worst_distance);
  EXPECT_GT(inv.pairs_away_from_goal, 200u);
  EXPECT_LT(inv.worst, 0.02);
}

TEST_F(DatasetGeneration, RecoveryStartsPastTheGoalKeepTheLabelInvariant) {
  // Recovery starts on the same vertical line, half of them past the grasp position: the labels
  // on the way back agree with each other as the approach's do.
  GeneratorConfig c = test::vertical_config();
  c.recovery.fraction = 0.5;
  c.recovery.radius_max = 0.0;
  const auto path = scratch_path("invariant_recovery.h5");
  generate_dataset(path, c, options(1200, 2, 23));
  const Invariant inv = measure_invariant(path, c, 0.001);
  std::printf("consistent with recovery starts: worst label difference %.2f%% over %zu pairs\n",
              100 * inv.worst, inv.pairs);
  EXPECT_GT(inv.pairs_away_from_goal, 200u);
  EXPECT_LT(inv.worst, 0.02);
}

TEST_F(DatasetGeneration, PaperLiteralLabelsViolateTheInvariant) {
  // The fixed-duration spline of the paper gives the same pose different labels depending on
  // where the demonstration started: the same measurement fails by far.
  GeneratorConfig c = test::vertical_config();
  c.mode = ExpertMode::PaperLiteral;
  const auto path = scratch_path("literal.h5");
  generate_dataset(path, c, options(1200, 2, 21));
  const Invariant inv = measure_invariant(path, c, 0.001);
  RecordProperty("worst_label_difference_percent", std::to_string(100 * inv.worst));
  std::printf("paper-literal: worst label difference %.1f%% of the range over %zu pairs\n",
              100 * inv.worst, inv.pairs);
  EXPECT_GT(inv.pairs_away_from_goal, 200u);
  EXPECT_GT(inv.worst, 0.2);
}

TEST_F(DatasetGeneration, TheFileIsTheSameWithOneAndTwoThreads) {
  const GeneratorConfig c = test::small_config();
  const auto one = scratch_path("one.h5"), two = scratch_path("two.h5");
  const GenerationStats a = generate_dataset(one, c, options(500, 1));
  const GenerationStats b = generate_dataset(two, c, options(500, 2));
  EXPECT_EQ(a.pairs, b.pairs);
  EXPECT_EQ(a.demos, b.demos);
  EXPECT_EQ(a.threads, 1);
  EXPECT_EQ(b.threads, 2);
  const std::string bytes = file_bytes(one);
  EXPECT_GT(bytes.size(), 1000u);
  EXPECT_TRUE(bytes == file_bytes(two)) << "the dataset depends on the thread count";
  const GenerationStats other = generate_dataset(two, c, options(500, 2, 2));
  EXPECT_FALSE(bytes == file_bytes(two)) << "the seed changes nothing";
  (void)other;
}

TEST_F(DatasetGeneration, StoresWholeDemosUntilThePairsAreReached) {
  const GeneratorConfig c = test::small_config();
  const auto path = scratch_path("count.h5");
  const GenerationStats s = generate_dataset(path, c, options(300, 2));
  const dataset::Reader reader(path);
  EXPECT_EQ(reader.total_samples(), s.pairs);
  EXPECT_EQ(reader.demos().size(), s.demos);
  EXPECT_GE(s.pairs, 300u);
  // The smallest number of whole demos that reaches the request: without the last one it falls
  // short.
  EXPECT_LT(s.pairs - reader.demos().back().num_samples, 300u);
  for (std::size_t i = 0; i < reader.demos().size(); ++i) {
    EXPECT_EQ(reader.demos()[i].demo, i);  // demo_0 .. demo_{K-1}, no gaps
  }
  EXPECT_EQ(s.unconverged_demos, 0u);
  EXPECT_GE(s.start_attempts, s.demos);
  EXPECT_GT(s.pairs_per_s, 0.0);
}

TEST_F(DatasetGeneration, TheLayoutIsTheDocumentedOne) {
  GeneratorConfig c = test::small_config();
  c.image.channels = 3;
  const auto path = scratch_path("layout.h5");
  generate_dataset(path, c, options(150, 2, 9));
  const dataset::Reader reader(path);
  EXPECT_EQ(reader.image_format(), (dataset::ImageFormat{64, 64, 3}));
  EXPECT_EQ(reader.action_names(), (std::vector<std::string>{"vx", "vy", "vz", "width"}));
  const auto lo = c.action_min(), hi = c.action_max();
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(reader.action_min()[i], lo[i]);
    EXPECT_EQ(reader.action_max()[i], hi[i]);
  }
  const nlohmann::json env = nlohmann::json::parse(reader.env_args());
  EXPECT_EQ(env["seed"], 9);
  EXPECT_EQ(env["mode"], "consistent");
  EXPECT_EQ(env["image"]["channels"], 3);
  EXPECT_EQ(reader.env_args(), to_json(c, 9));
  EXPECT_FALSE(reader.split("train").empty());
  EXPECT_FALSE(reader.split("valid").empty());
  // Each demo: its ball, its target image, states in units that agree with each other.
  DemoGenerator generator(c, panda());
  std::vector<std::uint8_t> target(reader.image_format().bytes());
  for (const dataset::DemoInfo& info : reader.demos()) {
    EXPECT_GE(info.ball_radius, c.object.radius_min);
    EXPECT_LE(info.ball_radius, c.object.radius_max);
    reader.read_target_image(info.demo, target);
    EXPECT_EQ(0, std::memcmp(target.data(), generator.target_image().data, target.size()));
    const dataset::DemoStates s = reader.read_states(info.demo);
    ASSERT_EQ(s.time.size(), info.num_samples);
    EXPECT_EQ(s.time[0], 0.0);
    for (std::size_t k = 0; k < info.num_samples; ++k) {
      // The ball rests where the demo put it; the camera is 0.1 m or so above the TCP, along
      // the same axis (the camera looks down the hand).
      EXPECT_NEAR(s.ball_position[3 * k + 2], info.ball_radius, 1e-12);
      const Eigen::Isometry3d cam = test::pose_from(&s.camera_pose[7 * k]);
      const Eigen::Isometry3d tcp = test::pose_from(&s.tcp_pose[7 * k]);
      EXPECT_NEAR(cam.linear().col(2).dot(tcp.linear().col(2)), 1.0, 1e-6);
      EXPECT_GT(cam.translation().z(), tcp.translation().z());
      EXPECT_GE(s.command[4 * k + 3], 2 * info.ball_radius - 1e-12);
      EXPECT_LE(s.command[4 * k + 3], c.gripper_max_width + 1e-12);
    }
    // The same demo generated alone is the same numbers (the file holds what the generator made).
    const DemoResult r = generator.generate(9, info.demo);
    EXPECT_EQ(r.demo.states.joint_positions, s.joint_positions);
    const std::span<const float> a = reader.actions(info.demo);
    EXPECT_TRUE(std::equal(a.begin(), a.end(), r.demo.actions.begin(), r.demo.actions.end()));
  }
  // Images read back are the generator's, byte for byte (first and last of demo 0).
  const DemoResult r0 = generator.generate(9, 0);
  const dataset::ImageFormat f = reader.image_format();
  std::vector<std::uint8_t> images(2 * f.bytes());
  const std::uint32_t last = static_cast<std::uint32_t>(r0.demo.num_samples - 1);
  const std::vector<dataset::SampleRef> refs = {{0, 0}, {0, last}};
  reader.read_samples(refs, images, {});
  EXPECT_EQ(0, std::memcmp(images.data(), r0.demo.current_images.data(), f.bytes()));
  EXPECT_EQ(0, std::memcmp(images.data() + f.bytes(),
                           r0.demo.current_images.data() + last * f.bytes(), f.bytes()));
}

TEST_F(DatasetGeneration, AnUnwritableFolderIsAFileErrorAndLeavesNothing) {
  const std::filesystem::path path = scratch_path("missing") / "sub" / "D.h5";
  try {
    generate_dataset(path, test::small_config(), options(50, 1));
    FAIL() << "wrote into a missing folder";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("D.h5"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST_F(DatasetGeneration, RejectsBadOptionsBeforeWriting) {
  const auto path = scratch_path("bad.h5");
  GenerationOptions o = options(0, 1);
  EXPECT_THROW(generate_dataset(path, test::small_config(), o), ConfigError);
  o = options(10, -1);
  EXPECT_THROW(generate_dataset(path, test::small_config(), o), ConfigError);
  GeneratorConfig c = test::small_config();
  c.object.radius_min = 0.05;
  c.object.radius_max = 0.02;
  EXPECT_THROW(generate_dataset(path, c, options(10, 1)), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST_F(DatasetGeneration, CancellingLeavesNoFileAndNoTemporary) {
  const auto path = scratch_path("cancel.h5");
  std::atomic<bool> cancel{false};
  GenerationOptions o = options(1000000, 2);
  o.cancel = &cancel;
  o.progress_interval_s = 0.01;
  o.on_progress = [&](const GenerationProgress& p) {
    if (p.demos >= 2) cancel.store(true);
  };
  const GenerationStats s = generate_dataset(path, test::small_config(), o);
  EXPECT_TRUE(s.cancelled);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(temporary_path_for(path)));
}

TEST_F(DatasetGeneration, ARerunRemovesTheTemporaryOfAKilledRun) {
  // What kill -9 leaves: "<path>.tmp-<pid>" of a process that no longer exists.
  const auto path = scratch_path("stale.h5");
  const std::filesystem::path stale = path.string() + ".tmp-999999999";
  write_file_atomically(stale, "half a file");
  generate_dataset(path, test::small_config(), options(50, 1));
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(stale));
}

}  // namespace
}  // namespace seegrasp::expert
