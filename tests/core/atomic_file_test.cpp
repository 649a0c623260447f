#include "seegrasp/core/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "seegrasp/core/error.hpp"

namespace seegrasp {
namespace fs = std::filesystem;

class AtomicFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("seegrasp_atomic_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(AtomicFile, WritesAndReadsBack) {
  const auto path = dir_ / "a.bin";
  write_file_atomically(path, "hello");
  EXPECT_EQ(read_file(path, 100), "hello");
  EXPECT_FALSE(fs::exists(temporary_path_for(path)));
}

TEST_F(AtomicFile, ReplacesAnOldFileWhole) {
  const auto path = dir_ / "a.bin";
  write_file_atomically(path, "old contents");
  write_file_atomically(path, "new");
  EXPECT_EQ(read_file(path, 100), "new");
}

TEST_F(AtomicFile, AFailedWriteKeepsTheOldFileAndLeavesNoTemporary) {
  const auto path = dir_ / "a.bin";
  write_file_atomically(path, "old");
  EXPECT_THROW(write_file_atomically_with(path,
                                          [](const fs::path& tmp) {
                                            write_file_atomically(tmp, "partial");
                                            throw FileError("simulated failure");
                                          }),
               FileError);
  EXPECT_EQ(read_file(path, 100), "old");
  EXPECT_FALSE(fs::exists(temporary_path_for(path)));
}

TEST_F(AtomicFile, UnwritableFolderNamesThePath) {
  const auto path = dir_ / "missing" / "a.bin";
  try {
    write_file_atomically(path, "x");
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
}

TEST_F(AtomicFile, ReadRefusesFilesOverTheLimitBeforeAllocating) {
  const auto path = dir_ / "big.bin";
  write_file_atomically(path, std::string(1000, 'x'));
  EXPECT_THROW(read_file(path, 999), FileError);
  EXPECT_THROW(read_file(dir_ / "nope.bin", 999), FileError);
}

}  // namespace seegrasp
