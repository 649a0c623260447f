// audit_dataset (what `seegrasp inspect` prints).
#include "seegrasp/dataset/audit.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include "hdf5_edit.hpp"
#include "seegrasp/core/error.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::dataset {
namespace {
using testing::demo_length;
using testing::make_demo;
using testing::small_config;
using testing::TempDir;
using testing::write_dataset;

constexpr std::size_t kDemos = 5;
constexpr std::size_t kBase = 10;

TEST(DatasetAudit, SummarisesEveryDemoAndLabel) {
  TempDir dir;
  const WriterConfig config = small_config(32, 3);
  write_dataset(dir / "d.h5", config, kDemos, kBase);
  const Reader reader(dir / "d.h5");
  std::uint64_t last_progress = 0;
  const DatasetAudit r = audit_dataset(
      reader, {.threads = 2, .progress = [&](std::uint64_t done, std::uint64_t total) {
                 EXPECT_GE(done, last_progress);
                 EXPECT_LE(done, total);
                 last_progress = done;
               }});
  EXPECT_EQ(last_progress, r.samples);
  EXPECT_EQ(r.demos, kDemos);
  EXPECT_EQ(r.image, config.image);
  EXPECT_EQ(r.samples_per_demo_min, kBase);
  EXPECT_EQ(r.samples_per_demo_max, kBase + 2);
  EXPECT_EQ(r.env_args_bytes, config.env_args.size());
  EXPECT_EQ(r.env_args_digest, fnv1a64_hex(config.env_args));
  EXPECT_EQ(fnv1a64_hex(""), "cbf29ce484222325");  // FNV-1a's offset basis
  EXPECT_NE(r.storage.find("deflate level 1"), std::string::npos) << r.storage;

  std::array<double, 4> lo{1, 1, 1, 1}, hi{0, 0, 0, 0}, sum{};
  std::uint64_t n = 0;
  double rmin = 1, rmax = 0;
  for (std::size_t i = 0; i < kDemos; ++i) {
    const Demo d = make_demo(i, demo_length(i, kBase), config.image);
    rmin = std::min(rmin, d.ball_radius);
    rmax = std::max(rmax, d.ball_radius);
    for (std::size_t k = 0; k < d.actions.size(); ++k) {
      lo[k % 4] = std::min<double>(lo[k % 4], d.actions[k]);
      hi[k % 4] = std::max<double>(hi[k % 4], d.actions[k]);
      sum[k % 4] += d.actions[k];
    }
    n += d.num_samples;
  }
  EXPECT_EQ(r.samples, n);
  EXPECT_EQ(r.ball_radius_min, rmin);
  EXPECT_EQ(r.ball_radius_max, rmax);
  for (std::size_t a = 0; a < 4; ++a) {
    EXPECT_EQ(r.actions[a].name, config.action_names[a]);
    EXPECT_EQ(r.actions[a].min, lo[a]);
    EXPECT_EQ(r.actions[a].max, hi[a]);
    EXPECT_NEAR(r.actions[a].mean, sum[a] / double(n), 1e-12);
    EXPECT_EQ(r.actions[a].limit_min, config.action_min[a]);
    EXPECT_EQ(r.actions[a].limit_max, config.action_max[a]);
  }
  ASSERT_EQ(r.splits.size(), 2u);
  EXPECT_EQ(r.splits[0].name, "train");
  EXPECT_EQ(r.splits[0].demos + r.splits[1].demos, kDemos);
  EXPECT_EQ(r.splits[0].samples + r.splits[1].samples, n);
}

// The Reader itself refuses such a file when it opens it (every caller, not the audit only).
TEST(DatasetAudit, NonFiniteStatesAreRefusedAtOpenNamingTheDemo) {
  TempDir dir;
  const WriterConfig config = small_config(16, 1);
  write_dataset(dir / "d.h5", config, 3, 4);
  const std::size_t n = demo_length(1, 4);
  testing::edit_file(dir / "d.h5", [&](hid_t f) {
    std::vector<double> pose(n * 7, 0.0);
    pose[9] = std::nan("");
    testing::replace_dataset(f, "/data/demo_1/states/tcp_pose", H5T_NATIVE_DOUBLE, {n, 7},
                             pose.data());
  });
  try {
    const Reader reader(dir / "d.h5");
    audit_dataset(reader);
    FAIL() << "NaN accepted";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("/data/demo_1: states/tcp_pose[1][2]"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace seegrasp::dataset
