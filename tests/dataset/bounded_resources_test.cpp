// Bounded resources for datasets: files whose metadata claims far more data than they
// hold are refused with a FormatError naming the object, and the heap does not grow by what they
// claim first (tests/support/allocation_tracker.hpp measures the growth of the whole process,
// libhdf5 included). The labels (16 bytes a sample) are the one thing the reader keeps in memory,
// so a demo claiming 2^24 samples is the case that matters most.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "allocation_tracker.hpp"
#include "hdf5_edit.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::dataset {
namespace {

namespace fs = std::filesystem;
using testing::edit_file;
using testing::replace_dataset;

constexpr std::uint64_t kAllowedGrowth = 8u << 20;  // 8 MB, far below every claim here

struct Refusal {
  std::string message;
  std::uint64_t growth = 0;
};

Refusal open(const fs::path& path) {
  Refusal r;
  const test::HeapPeak peak;
  try {
    const Reader reader(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const FormatError& e) {
    r.message = e.what();
  }
  r.growth = peak.growth();
  return r;
}

class BoundedDataset : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = testing::small_config(32, 1);
    path_ = dir_.path() / "d.h5";
    testing::write_dataset(path_, config_, 3, 6);
  }
  testing::TempDir dir_;
  WriterConfig config_;
  fs::path path_;
};

TEST_F(BoundedDataset, TheTrackerSeesHdf5sAllocations) {
  ASSERT_TRUE(test::allocation_tracking_available());
  const test::HeapPeak peak;
  { const Reader reader(path_); }
  EXPECT_GT(peak.growth(), 0u);
}

// Every dataset of demo_0 claims 2^24 samples (the most a demo may have) but none is written:
// 256 MB of labels, 16 GB of images, 3 GB of states, none of it in a file of ~100 KB.
TEST_F(BoundedDataset, ADemoClaimingMillionsOfUnwrittenSamplesIsRefusedBeforeItsLabelsAreRead) {
  const hsize_t n = hsize_t{1} << 24;
  edit_file(path_, [&](hid_t f) {
    const std::string demo = "/data/demo_0";
    testing::set_int_attribute(f, demo, "num_samples", static_cast<std::int64_t>(n));
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk[4] = {1, 32, 32, 1};
    H5Pset_chunk(dcpl, 4, chunk);
    H5Pset_deflate(dcpl, 1);
    replace_dataset(f, demo + "/obs/current_image", H5T_NATIVE_UINT8, {n, 32, 32, 1}, nullptr,
                    dcpl);
    H5Pclose(dcpl);
    replace_dataset(f, demo + "/actions", H5T_IEEE_F32LE, {n, 4}, nullptr);
    for (const auto& [name, width] : std::vector<std::pair<std::string, hsize_t>>{
             {"joint_positions", 7},
             {"tcp_pose", 7},
             {"camera_pose", 7},
             {"ball_position", 3},
             {"command", 4}}) {
      replace_dataset(f, demo + "/states/" + name, H5T_IEEE_F64LE, {n, width}, nullptr);
    }
    replace_dataset(f, demo + "/states/time", H5T_IEEE_F64LE, {n}, nullptr);
  });
  ASSERT_LT(fs::file_size(path_), 1u << 20);
  const Refusal r = open(path_);
  EXPECT_NE(r.message.find(path_.string()), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("/data/demo_0"), std::string::npos) << r.message;
  EXPECT_LT(r.growth, kAllowedGrowth) << r.message;
}

TEST_F(BoundedDataset, ImagesClaiming50000By50000PixelsAreRefusedFromTheirShape) {
  edit_file(path_, [&](hid_t f) {
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk[4] = {1, 64, 64, 3};
    H5Pset_chunk(dcpl, 4, chunk);
    replace_dataset(f, "/data/demo_0/obs/current_image", H5T_NATIVE_UINT8, {6, 50000, 50000, 3},
                    nullptr, dcpl);
    H5Pclose(dcpl);
  });
  const Refusal r = open(path_);
  EXPECT_NE(r.message.find("/data/demo_0/obs/current_image"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("50000 x 50000"), std::string::npos) << r.message;
  EXPECT_LT(r.growth, kAllowedGrowth);
}

TEST_F(BoundedDataset, ASampleCountBeyondTheLimitIsRefusedFromTheAttribute) {
  edit_file(path_, [](hid_t f) {
    testing::set_int_attribute(f, "/data/demo_2", "num_samples", std::int64_t{1} << 40);
  });
  const Refusal r = open(path_);
  EXPECT_NE(r.message.find("num_samples = 1099511627776"), std::string::npos) << r.message;
  EXPECT_LT(r.growth, kAllowedGrowth);
}

TEST_F(BoundedDataset, ATruncatedFileIsRefusedBeforeItsDataAreRead) {
  const auto size = fs::file_size(path_);
  fs::resize_file(path_, size / 2);
  const Refusal r = open(path_);
  EXPECT_NE(r.message.find("truncated"), std::string::npos) << r.message;
  EXPECT_LT(r.growth, kAllowedGrowth);
}

}  // namespace
}  // namespace seegrasp::dataset
