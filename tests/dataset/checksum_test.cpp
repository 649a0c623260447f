// The file's checksums: a damaged bit in any chunk the writer stores (images, target, labels,
// states, masks) or in the metadata (attributes) is refused, naming the dataset and the chunk;
// files without checksums (older ones, other writers) are read as before, with a warning.
// bitflip_sweep_test.cpp flips bits all over a file.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "read_everything.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/core/warning.hpp"
#include "seegrasp/dataset/audit.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::dataset {
namespace {
namespace fs = std::filesystem;
using testing::everything;
using testing::file_bytes;
using testing::small_config;
using testing::TempDir;
using testing::WarningsCaught;
using testing::write_bytes;
using testing::write_dataset;

// Where chunk `index` of dataset `name` lies in the file.
std::pair<haddr_t, hsize_t> chunk_location(const fs::path& path, const std::string& name,
                                           hsize_t index) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(file, 0);
  const hid_t ds = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  EXPECT_GE(ds, 0) << name;
  const hid_t space = H5Dget_space(ds);
  hsize_t offset[4] = {};
  unsigned mask = 0;
  haddr_t address = 0;
  hsize_t size = 0;
  EXPECT_GE(H5Dget_chunk_info(ds, space, index, offset, &mask, &address, &size), 0) << name;
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(file);
  return {address, size};
}

void flip_bit(const fs::path& path, std::uint64_t byte, int bit) {
  std::string bytes = file_bytes(path);
  ASSERT_LT(byte, bytes.size());
  bytes[byte] = static_cast<char>(bytes[byte] ^ (1 << bit));
  write_bytes(path, bytes);
}

class DatasetChecksums : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = small_config(24, 1);
    path_ = dir_ / "d.h5";
    write_dataset(path_, config_, 4, 6);
  }

  // The FormatError that reading everything of `path` throws (at open or when read).
  static std::string refusal(const fs::path& path) {
    try {
      const Reader reader(path, {.isolation_timeout_s = 20});
      everything(reader);
    } catch (const FormatError& e) {
      return e.what();
    }
    ADD_FAILURE() << path << " was read without error";
    return {};
  }

  // Flips a bit in the middle of chunk `chunk` of `name`, and expects a refusal naming the
  // dataset, the chunk and the checksum.
  void expect_detected(const std::string& name, hsize_t chunk,
                       const std::vector<std::string>& fragments) {
    const auto [address, size] = chunk_location(path_, name, chunk);
    ASSERT_GT(size, 8u) << name;
    flip_bit(path_, address + size / 2, 3);
    const std::string message = refusal(path_);
    EXPECT_NE(message.find(name), std::string::npos) << message;
    EXPECT_NE(message.find("Fletcher-32"), std::string::npos) << message;
    for (const auto& f : fragments) {
      EXPECT_NE(message.find(f), std::string::npos) << "[" << f << "] not in: " << message;
    }
    write_dataset(path_, config_, 4, 6);  // undamaged again for the next case
  }

  TempDir dir_;
  WriterConfig config_;
  fs::path path_;
};

TEST_F(DatasetChecksums, AFlippedBitInAnyChunkIsRefusedNamingTheDatasetAndChunk) {
  ASSERT_TRUE(Reader(path_).datasets_without_checksum().empty());
  expect_detected("/data/demo_1/obs/current_image", 4, {"sample 4", "chunk 4"});
  expect_detected("/data/demo_2/target_image", 0, {"chunk 0"});
  expect_detected("/data/demo_0/actions", 0, {"labels", "chunk 0"});
  expect_detected("/data/demo_3/states/camera_pose", 0, {"chunk 0"});
  expect_detected("/data/demo_3/states/time", 0, {"chunk 0"});
  expect_detected("/mask/train", 0, {"demo names", "chunk 0"});
}

// Attributes sit in object headers, which the 1.8 file format checksums: a changed ball radius
// is refused, not read as another radius.
TEST_F(DatasetChecksums, AFlippedBitInAnAttributeIsRefused) {
  const double radius =
      testing::make_demo(2, testing::demo_length(2, 6), config_.image).ball_radius;
  std::string bytes = file_bytes(path_);
  char pattern[sizeof radius];
  std::memcpy(pattern, &radius, sizeof radius);
  const std::size_t at = bytes.find(std::string(pattern, sizeof pattern));
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(bytes.find(std::string(pattern, sizeof pattern), at + 1), std::string::npos);
  flip_bit(path_, at + 5, 0);
  const std::string message = refusal(path_);
  EXPECT_NE(message.find("checksum"), std::string::npos) << message;
}

TEST_F(DatasetChecksums, AFileWithoutChecksumsIsReadTheSameWithAWarning) {
  WriterConfig old = config_;
  old.checksums = false;
  write_dataset(dir_ / "old.h5", old, 4, 6);
  std::string reference;
  {
    WarningsCaught caught;
    reference = everything(Reader(path_));
    EXPECT_TRUE(caught.messages().empty());
  }
  WarningsCaught caught;
  const Reader reader(dir_ / "old.h5");
  EXPECT_EQ(everything(reader), reference);
  ASSERT_EQ(caught.messages().size(), 1u);
  const std::string& warning = caught.messages()[0];
  EXPECT_NE(warning.find("old.h5"), std::string::npos) << warning;
  EXPECT_NE(warning.find("no Fletcher-32 checksums on"), std::string::npos) << warning;
  for (const char* d :
       {"obs/current_image", "target_image", "actions", "states/time", "/mask/train", "metadata"}) {
    EXPECT_NE(warning.find(d), std::string::npos) << d << " not in: " << warning;
  }
  const std::vector<std::string> missing = reader.datasets_without_checksum();
  EXPECT_EQ(missing.size(), 12u);  // 2 images, labels, 6 states, 2 masks, the metadata
  EXPECT_EQ(audit_dataset(reader).without_checksum, missing);
}

}  // namespace
}  // namespace seegrasp::dataset
