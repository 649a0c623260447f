// Our Fletcher-32 against the chunks libhdf5's own filter writes: the reader verifies raw chunks
// with it and the writer stores its checksums, so both must be HDF5's to the bit.
#include "fletcher32.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "seegrasp/core/rng.hpp"

namespace seegrasp::dataset::detail {
namespace {

namespace fs = std::filesystem;

// Writes `data` as one chunk of a 1-D uint8 dataset with only the Fletcher-32 filter, and
// returns the chunk as stored (the data and the 4 checksum bytes).
std::vector<std::uint8_t> chunk_written_by_hdf5(const std::vector<std::uint8_t>& data) {
  const fs::path path = fs::temp_directory_path() /
                        ("seegrasp_fletcher32_" + std::to_string(::getpid()) + ".h5");
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t n = data.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &n);
  H5Pset_fletcher32(dcpl);
  const hid_t ds = H5Dcreate2(file, "d", H5T_STD_U8LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dwrite(ds, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  const hsize_t offset = 0;
  hsize_t stored = 0;
  H5Dget_chunk_storage_size(ds, &offset, &stored);
  std::vector<std::uint8_t> chunk(static_cast<std::size_t>(stored));
  std::uint32_t mask = 0;
  H5Dread_chunk(ds, H5P_DEFAULT, &offset, &mask, chunk.data());
  H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Fclose(file);
  fs::remove(path);
  return chunk;
}

TEST(Fletcher32, MatchesWhatLibhdf5StoresForAnyLengthAndContent) {
  Rng rng(3);
  for (const std::size_t size : {1u, 2u, 3u, 719u, 720u, 721u, 7201u, 100000u}) {
    for (const int fill : {-1, 0, 255}) {  // random, all zeros, all ones (the sums' worst case)
      std::vector<std::uint8_t> data(size);
      for (auto& b : data) b = fill < 0 ? static_cast<std::uint8_t>(rng.below(256)) : fill;
      const std::vector<std::uint8_t> chunk = chunk_written_by_hdf5(data);
      ASSERT_EQ(chunk.size(), size + 4);
      const StoredChecksum c = check_fletcher32(chunk.data(), chunk.size());
      EXPECT_TRUE(c.matches()) << size << " bytes, fill " << fill << ": stored " << std::hex
                               << c.stored << ", ours " << c.computed;
      std::vector<std::uint8_t> ours = data;
      append_fletcher32(ours);
      EXPECT_EQ(ours, chunk) << size << " bytes, fill " << fill;
    }
  }
}

TEST(Fletcher32, EverySingleBitFlipChangesTheChecksum) {
  Rng rng(4);
  std::vector<std::uint8_t> chunk(2000);
  for (auto& b : chunk) b = static_cast<std::uint8_t>(rng.below(256));
  append_fletcher32(chunk);
  ASSERT_TRUE(check_fletcher32(chunk.data(), chunk.size()).matches());
  int missed = 0;
  for (std::size_t bit = 0; bit < 8 * chunk.size(); ++bit) {
    chunk[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    missed += check_fletcher32(chunk.data(), chunk.size()).matches() ? 1 : 0;
    chunk[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
  }
  EXPECT_EQ(missed, 0);
  EXPECT_FALSE(check_fletcher32(chunk.data(), 3).matches());  // too short to hold one
}

}  // namespace
}  // namespace seegrasp::dataset::detail
