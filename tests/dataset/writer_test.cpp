// The writer: round trip through the reader, configuration checks, ordering, determinism and
// atomicity (kill, failure, full disk).
#include "seegrasp/dataset/writer.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <thread>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::dataset {
namespace {
namespace fs = std::filesystem;
using testing::demo_length;
using testing::make_demo;
using testing::small_config;
using testing::TempDir;
using testing::write_dataset;

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<fs::path> temporaries_of(const fs::path& final_path) {
  std::vector<fs::path> found;
  const std::string prefix = final_path.filename().string() + ".tmp-";
  for (const auto& e : fs::directory_iterator(final_path.parent_path())) {
    if (e.path().filename().string().rfind(prefix, 0) == 0) found.push_back(e.path());
  }
  return found;
}

void expect_round_trip(int channels) {
  TempDir dir;
  const fs::path path = dir / "d.h5";
  const WriterConfig config = small_config(32, channels);
  constexpr std::size_t kDemos = 5;
  write_dataset(path, config, kDemos, 10);

  const Reader reader(path);
  EXPECT_EQ(reader.image_format(), config.image);
  ASSERT_EQ(reader.demos().size(), kDemos);
  EXPECT_EQ(reader.env_args(), config.env_args);
  EXPECT_EQ(reader.action_names(), config.action_names);
  for (std::size_t a = 0; a < kActionDim; ++a) {
    EXPECT_EQ(reader.action_min()[a], config.action_min[a]);
    EXPECT_EQ(reader.action_max()[a], config.action_max[a]);
  }
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < kDemos; ++i) {
    const Demo expected = make_demo(i, demo_length(i, 10), config.image);
    const DemoInfo& info = reader.demos()[i];
    EXPECT_EQ(info.demo, i);
    EXPECT_EQ(info.name, "demo_" + std::to_string(i));
    ASSERT_EQ(info.num_samples, expected.num_samples);
    EXPECT_EQ(info.ball_radius, expected.ball_radius);
    total += info.num_samples;

    std::vector<SampleRef> refs;
    for (std::uint32_t k = 0; k < info.num_samples; ++k) refs.push_back({info.demo, k});
    std::vector<std::uint8_t> images(refs.size() * config.image.bytes());
    std::vector<float> actions(refs.size() * kActionDim);
    reader.read_samples(refs, images, actions);
    EXPECT_EQ(images, expected.current_images) << info.name;
    EXPECT_EQ(actions, expected.actions) << info.name;
    const auto held = reader.actions(info.demo);
    EXPECT_TRUE(
        std::equal(held.begin(), held.end(), expected.actions.begin(), expected.actions.end()));

    std::vector<std::uint8_t> target(config.image.bytes());
    reader.read_target_image(info.demo, target);
    EXPECT_EQ(target, expected.target_image) << info.name;

    const DemoStates s = reader.read_states(info.demo);
    EXPECT_EQ(s.joint_positions, expected.states.joint_positions);
    EXPECT_EQ(s.tcp_pose, expected.states.tcp_pose);
    EXPECT_EQ(s.camera_pose, expected.states.camera_pose);
    EXPECT_EQ(s.ball_position, expected.states.ball_position);
    EXPECT_EQ(s.command, expected.states.command);
    EXPECT_EQ(s.time, expected.states.time);
  }
  EXPECT_EQ(reader.total_samples(), total);

  // The split: by demonstration, what choose_valid_demos says, the rest in train, both ascending.
  const std::vector<std::size_t> valid =
      choose_valid_demos(kDemos, config.valid_fraction, config.split_seed);
  ASSERT_EQ(reader.split("valid").size(), valid.size());
  for (std::size_t k = 0; k < valid.size(); ++k) EXPECT_EQ(reader.split("valid")[k], valid[k]);
  std::vector<std::uint32_t> train;
  for (std::uint32_t i = 0; i < kDemos; ++i) {
    if (std::find(valid.begin(), valid.end(), i) == valid.end()) train.push_back(i);
  }
  EXPECT_EQ(reader.split("train"), train);
  EXPECT_EQ(reader.split_names(), (std::vector<std::string>{"train", "valid"}));
}

TEST(DatasetWriter, RoundTripsEveryArrayAndAttributeInGray) { expect_round_trip(1); }
TEST(DatasetWriter, RoundTripsEveryArrayAndAttributeInRgb) { expect_round_trip(3); }

TEST(DatasetWriter, YawLabelsRoundTripAndComeWithTheirRangeOrNotAtAll) {
  TempDir dir;
  WriterConfig config = small_config(16, 1);
  config.yaw_rate_limit = 0.8;
  {
    Writer writer(dir / "yaw.h5", config);
    Demo plain = make_demo(0, 4, config.image);
    EXPECT_THROW(writer.add_demo(0, plain), ConfigError) << "a yaw dataset needs every demo's";
    for (std::size_t i = 0; i < 3; ++i) {
      Demo d = make_demo(i, 4, config.image);
      for (std::size_t k = 0; k < d.num_samples; ++k) d.yaw_actions.push_back(0.1f * (i + k));
      writer.add_demo(i, std::move(d));
    }
    writer.finish();
  }
  const Reader reader(dir / "yaw.h5");
  EXPECT_TRUE(reader.has_yaw());
  EXPECT_EQ(reader.yaw_rate_limit(), 0.8);
  for (std::uint32_t i = 0; i < 3; ++i) {
    const auto yaw = reader.yaw_actions(i);
    ASSERT_EQ(yaw.size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(yaw[k], 0.1f * (i + k));
  }
  // A dataset without yaw has none, and refuses a demo carrying them.
  const WriterConfig plain_config = small_config(16, 1);
  write_dataset(dir / "plain.h5", plain_config, 2, 4);
  EXPECT_FALSE(Reader(dir / "plain.h5").has_yaw());
  EXPECT_TRUE(Reader(dir / "plain.h5").yaw_actions(0).empty());
  Writer other(dir / "other.h5", plain_config);
  Demo with = make_demo(0, 2, plain_config.image);
  with.yaw_actions = {0.5f, 0.5f};
  EXPECT_THROW(other.add_demo(0, with), ConfigError);
  with.yaw_actions = {0.5f, 1.5f};
  EXPECT_THROW(with.validate(plain_config.image), ConfigError) << "outside [0, 1]";
  config.yaw_rate_limit = -1.0;
  EXPECT_THROW(config.validate(), ConfigError);
}

TEST(DatasetWriter, ValidatesItsConfigNamingTheField) {
  const auto message = [](WriterConfig c) -> std::string {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  WriterConfig good = small_config(32, 3);
  EXPECT_EQ(message(good), "");
  WriterConfig c = good;
  c.image.channels = 2;
  EXPECT_NE(message(c).find("image.channels"), std::string::npos);
  c = good;
  c.image.height = 0;
  EXPECT_NE(message(c).find("image.height"), std::string::npos);
  c = good;
  c.action_max[2] = c.action_min[2];
  EXPECT_NE(message(c).find("action_max[2]"), std::string::npos);
  c = good;
  c.action_min[1] = std::nan("");
  EXPECT_NE(message(c).find("action_min[1]"), std::string::npos);
  c = good;
  c.action_min.pop_back();
  EXPECT_NE(message(c).find("action_min.size()"), std::string::npos);
  c = good;
  c.valid_fraction = 1.0;
  EXPECT_NE(message(c).find("valid_fraction"), std::string::npos);
  c = good;
  c.compression_level = 10;
  EXPECT_NE(message(c).find("compression_level"), std::string::npos);
  c = good;
  c.env_args = std::string(kMaxEnvArgsBytes + 1, ' ');
  EXPECT_NE(message(c).find("env_args"), std::string::npos);
  c = good;
  c.action_names[3] = "";
  EXPECT_NE(message(c).find("action_names[3]"), std::string::npos);
  c = good;
  c.max_pending_demos = 0;
  EXPECT_NE(message(c).find("max_pending_demos"), std::string::npos);
}

TEST(DatasetWriter, RefusesADemoWhoseArraysDisagreeWithItsLength) {
  TempDir dir;
  const WriterConfig config = small_config(16, 1);
  Writer writer(dir / "d.h5", config);
  Demo d = make_demo(0, 4, config.image);
  d.states.time.pop_back();
  try {
    writer.add_demo(0, d);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("states.time has 3 values, expected 4"), std::string::npos)
        << e.what();
  }
  d = make_demo(0, 4, config.image);
  d.actions[5] = 1.5f;
  EXPECT_THROW(writer.add_demo(0, d), ConfigError);
  d = make_demo(0, 4, config.image);
  d.states.command[3] = std::nan("");
  EXPECT_THROW(writer.add_demo(0, d), ConfigError);
  d = make_demo(0, 4, config.image);
  d.current_images.resize(d.current_images.size() - 1);
  EXPECT_THROW(writer.add_demo(0, d), ConfigError);
  // A refused demo does not poison the writer.
  writer.add_demo(0, make_demo(0, 4, config.image));
  writer.finish();
}

TEST(DatasetWriter, RefusesDuplicateAndMissingIndices) {
  TempDir dir;
  const WriterConfig config = small_config(16, 1);
  {
    Writer writer(dir / "d.h5", config);
    writer.add_demo(0, make_demo(0, 3, config.image));
    EXPECT_THROW(writer.add_demo(0, make_demo(0, 3, config.image)), ConfigError);
    writer.add_demo(2, make_demo(2, 3, config.image));
    try {
      writer.finish();
      FAIL() << "expected Error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("demo 1 was never added"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(dir / "d.h5"));
  EXPECT_TRUE(temporaries_of(dir / "d.h5").empty());
  {
    Writer writer(dir / "e.h5", config);
    EXPECT_THROW(writer.finish(), Error);  // no demos
  }
  EXPECT_FALSE(fs::exists(dir / "e.h5"));
}

// Same inputs, any thread count, any arrival order: the same bytes.
TEST(DatasetWriter, WritesByteIdenticalFilesWhateverTheThreadCount) {
  TempDir dir;
  WriterConfig config = small_config(24, 3);
  constexpr std::size_t kDemos = 12;
  std::vector<Demo> demos;
  for (std::size_t i = 0; i < kDemos; ++i)
    demos.push_back(make_demo(i, demo_length(i, 6), config.image));

  write_dataset(dir / "reference.h5", config, kDemos, 6);
  const std::string reference = file_bytes(dir / "reference.h5");
  ASSERT_GT(reference.size(), 0u);

  for (const int compression_threads : {0, 1, 2, 4}) {
    for (const int producers : {1, 3}) {
      config.compression_threads = compression_threads;
      config.max_pending_demos = 2;  // exercise the back pressure too
      const fs::path path = dir / ("t" + std::to_string(compression_threads) + "-p" +
                                   std::to_string(producers) + ".h5");
      {
        Writer writer(path, config);
        std::vector<std::thread> threads;
        for (int p = 0; p < producers; ++p) {
          // Producer p adds demos p, p + producers, ... : arrival order interleaves.
          threads.emplace_back([&, p] {
            for (std::size_t i = static_cast<std::size_t>(p); i < kDemos; i += producers) {
              writer.add_demo(i, demos[i]);
            }
          });
        }
        for (auto& t : threads) t.join();
        writer.finish();
        EXPECT_EQ(writer.demos_written(), kDemos);
      }
      EXPECT_EQ(file_bytes(path), reference)
          << compression_threads << " compression threads, " << producers << " producers";
    }
  }
}

TEST(DatasetWriter, LeavesNoFileWhenDestroyedBeforeFinish) {
  TempDir dir;
  const WriterConfig config = small_config(16, 1);
  {
    Writer writer(dir / "d.h5", config);
    writer.add_demo(0, make_demo(0, 3, config.image));
    EXPECT_EQ(temporaries_of(dir / "d.h5").size(), 1u);
  }
  EXPECT_FALSE(fs::exists(dir / "d.h5"));
  EXPECT_TRUE(temporaries_of(dir / "d.h5").empty());
}

TEST(DatasetWriter, KeepsTheOldFileWhenARewriteFails) {
  TempDir dir;
  const fs::path path = dir / "d.h5";
  WriterConfig config = small_config(16, 1);
  write_dataset(path, config, 3, 4);
  const std::string old_bytes = file_bytes(path);
  {
    Writer writer(path, config);
    writer.add_demo(0, make_demo(0, 5, config.image));
    writer.add_demo(2, make_demo(2, 5, config.image));
    EXPECT_THROW(writer.finish(), Error);  // demo 1 missing
  }
  EXPECT_EQ(file_bytes(path), old_bytes);
  {
    Writer writer(path, config);
    writer.add_demo(0, make_demo(0, 5, config.image));
  }  // abandoned
  EXPECT_EQ(file_bytes(path), old_bytes);
  EXPECT_TRUE(temporaries_of(path).empty());
  EXPECT_NO_THROW(Reader{path});
}

TEST(DatasetWriter, ReportsAnUnwritablePathNamingIt) {
  TempDir dir;
  const fs::path path = dir / "no-such-folder" / "d.h5";
  try {
    Writer writer(path, small_config(16, 1));
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

// A process killed mid-run leaves only its temporary; the next writer for that name removes it
// (its process is gone) and succeeds.
TEST(DatasetWriter, RecoversCleanlyAfterAWriterIsKilled) {
  TempDir dir;
  const fs::path path = dir / "d.h5";
  const WriterConfig config = small_config(16, 1);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    Writer writer(path, config);
    writer.add_demo(0, make_demo(0, 4, config.image));
    ::raise(SIGKILL);
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_FALSE(fs::exists(path));
  ASSERT_EQ(temporaries_of(path).size(), 1u);

  // A temporary of a live process (pid 1) is left alone.
  const fs::path live = fs::path(path.string() + ".tmp-1");
  std::ofstream(live) << "x";
  write_dataset(path, config, 2, 4);
  EXPECT_NO_THROW(Reader{path});
  const auto left = temporaries_of(path);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0], live);
}

// A full disk (simulated with RLIMIT_FSIZE: writes past the limit fail with EFBIG) is a FileError
// naming the file; the old file under the final name survives, no temporary is left.
TEST(DatasetWriter, ReportsAFullDiskAndKeepsTheOldFile) {
  TempDir dir;
  const fs::path path = dir / "d.h5";
  WriterConfig config = small_config(64, 3);
  write_dataset(path, config, 2, 3);
  const std::string old_bytes = file_bytes(path);

  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit limit{};
    limit.rlim_cur = limit.rlim_max = 256 * 1024;
    ::setrlimit(RLIMIT_FSIZE, &limit);
    int code = 1;
    try {
      config.compression_level = 0;  // stored blocks: 12 KB an image, the limit is reached fast
      Writer writer(path, config);
      for (std::size_t i = 0; i < 20; ++i) writer.add_demo(i, make_demo(i, 10, config.image));
      writer.finish();
      code = 2;  // should not get here
    } catch (const FileError& e) {
      code = std::string(e.what()).find(path.string()) != std::string::npos ? 0 : 3;
    } catch (...) {
      code = 4;
    }
    ::_exit(code);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0)
      << "0: FileError naming the file; 2: no error; 3: other message";
  EXPECT_EQ(file_bytes(path), old_bytes);
  EXPECT_TRUE(temporaries_of(path).empty());
}

TEST(DatasetWriter, SplitsByDemonstrationWithBothSplitsNonEmpty) {
  EXPECT_TRUE(choose_valid_demos(1, 0.5, 3).empty());
  EXPECT_EQ(choose_valid_demos(2, 0.01, 3).size(), 1u);
  EXPECT_EQ(choose_valid_demos(10, 0.99, 3).size(), 9u);
  EXPECT_TRUE(choose_valid_demos(10, 0.0, 3).empty());
  const auto a = choose_valid_demos(100, 0.1, 5);
  EXPECT_EQ(a.size(), 10u);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_EQ(a, choose_valid_demos(100, 0.1, 5));
  EXPECT_NE(a, choose_valid_demos(100, 0.1, 6));
}

TEST(DatasetWriter, KeepsAnExplicitValidationSplit) {
  TempDir dir;
  const fs::path path = dir / "d.h5";
  const WriterConfig config = small_config(16, 1);
  {
    Writer writer(path, config);
    for (std::size_t i = 0; i < 5; ++i) writer.add_demo(i, make_demo(i, 3, config.image));
    writer.finish({1, 4});
  }
  const Reader reader(path);
  EXPECT_EQ(reader.split("valid"), (std::vector<std::uint32_t>{1, 4}));
  EXPECT_EQ(reader.split("train"), (std::vector<std::uint32_t>{0, 2, 3}));
}

TEST(DatasetWriter, RefusesAnExplicitSplitOutOfOrderOrNamingAMissingDemo) {
  TempDir dir;
  const fs::path path = dir / "d.h5";
  const WriterConfig config = small_config(16, 1);
  {
    Writer writer(path, config);
    for (std::size_t i = 0; i < 3; ++i) writer.add_demo(i, make_demo(i, 3, config.image));
    try {
      writer.finish({2, 1});
      FAIL() << "a descending split was accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("valid_demos[1] = 1"), std::string::npos) << e.what();
    }
  }
  {
    Writer writer(path, config);
    for (std::size_t i = 0; i < 3; ++i) writer.add_demo(i, make_demo(i, 3, config.image));
    try {
      writer.finish({0, 3});
      FAIL() << "a split naming demo 3 of 3 was accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("names demo 3"), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(temporaries_of(path).empty());
}

}  // namespace
}  // namespace seegrasp::dataset
