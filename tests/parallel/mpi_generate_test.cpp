// `mpirun -np 2 seegrasp generate` against one process: each demonstration depends on
// (seed, its index) only, the shards are merged through the same writer, so the file is the
// one-process file: the same bytes, and (checked apart, to say what differs if the bytes ever
// do) the same demos, images, labels, states, masks and attributes. No shard is left behind.
#include <gtest/gtest.h>

#include "mpi_run.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "train_fixture.hpp"

namespace seegrasp::parallel {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> generate_args(const fs::path& out) {
  // 32 px gray: a demonstration takes tens of milliseconds.
  return {"generate", "--dataset", out.string(), "--pairs", "150", "--image-size", "32",
          "--seed", "11", "--threads", "1"};
}

void expect_same_contents(const dataset::Reader& a, const dataset::Reader& b) {
  ASSERT_EQ(a.image_format(), b.image_format());
  EXPECT_EQ(a.env_args(), b.env_args());
  EXPECT_EQ(a.action_names(), b.action_names());
  EXPECT_EQ(a.action_min(), b.action_min());
  EXPECT_EQ(a.action_max(), b.action_max());
  EXPECT_EQ(a.total_samples(), b.total_samples());
  EXPECT_EQ(a.split_names(), b.split_names());
  for (const auto& split : a.split_names()) EXPECT_EQ(a.split(split), b.split(split)) << split;
  ASSERT_EQ(a.demos().size(), b.demos().size());
  const std::size_t image = a.image_format().bytes();
  for (std::size_t k = 0; k < a.demos().size(); ++k) {
    const dataset::DemoInfo& da = a.demos()[k];
    const dataset::DemoInfo& db = b.demos()[k];
    ASSERT_EQ(da.demo, db.demo);
    ASSERT_EQ(da.num_samples, db.num_samples) << da.name;
    EXPECT_EQ(da.ball_radius, db.ball_radius) << da.name;
    std::vector<dataset::SampleRef> refs;
    for (std::uint32_t n = 0; n < da.num_samples; ++n) refs.push_back({da.demo, n});
    std::vector<std::uint8_t> ia(refs.size() * image), ib(ia.size()), ta(image), tb(image);
    std::vector<float> la(refs.size() * 4), lb(la.size());
    a.read_samples(refs, ia, la);
    b.read_samples(refs, ib, lb);
    EXPECT_TRUE(ia == ib) << da.name << ": images differ";
    EXPECT_TRUE(la == lb) << da.name << ": labels differ";
    a.read_target_image(da.demo, ta);
    b.read_target_image(db.demo, tb);
    EXPECT_TRUE(ta == tb) << da.name << ": target images differ";
    const dataset::DemoStates sa = a.read_states(da.demo), sb = b.read_states(db.demo);
    EXPECT_TRUE(sa.joint_positions == sb.joint_positions && sa.tcp_pose == sb.tcp_pose &&
                sa.camera_pose == sb.camera_pose && sa.ball_position == sb.ball_position &&
                sa.command == sb.command && sa.time == sb.time)
        << da.name << ": states differ";
  }
}

TEST(MpiGenerate, TwoRanksWriteTheOneRankFile) {
  train::testing::TempDir dir("mpigen");
  const auto one = testing::run(testing::cli({}, generate_args(dir / "one.h5")), dir / "one.log");
  ASSERT_TRUE(one.ok()) << one.output;
  const auto two = testing::run(
      testing::cli(testing::mpirun(2), generate_args(dir / "two.h5")), dir / "two.log");
  ASSERT_TRUE(two.ok()) << two.output;
  EXPECT_NE(two.output.find("2 ranks"), std::string::npos) << two.output;

  const dataset::Reader a(dir / "one.h5"), b(dir / "two.h5");
  EXPECT_GE(a.demos().size(), 3u);  // both ranks made demos
  expect_same_contents(a, b);
  EXPECT_TRUE(train::testing::bytes_of(dir / "one.h5") == train::testing::bytes_of(dir / "two.h5"))
      << "the contents agree but the bytes differ";
  // Only the dataset (and the logs) are left: no shard, no temporary.
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name == "one.h5" || name == "two.h5" || name.ends_with(".log")) << name;
  }
}

}  // namespace
}  // namespace seegrasp::parallel
