// The dataset contact sheet: a PNG grid of samples with their labels.
#include "seegrasp/report/contact_sheet.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "seegrasp/core/error.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::report {
namespace {
using dataset::Reader;
using dataset::WriterConfig;
using dataset::testing::small_config;
using dataset::testing::TempDir;
using dataset::testing::write_dataset;

TEST(ContactSheet, WritesAPngGridOfSamples) {
  TempDir dir;
  const WriterConfig config = small_config(32, 1);
  write_dataset(dir / "d.h5", config, 3, 6);
  const Reader reader(dir / "d.h5");
  write_contact_sheet(reader, dir / "sheet.png", {.samples = 8, .min_tile = 128, .columns = 3});
  const cv::Mat sheet = cv::imread((dir / "sheet.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(sheet.empty());
  // 9 tiles (target + 8) in 3 columns of 128-pixel images (32 x 4) with a text band below.
  EXPECT_EQ(sheet.cols, 3 * (128 + 2) + 2);
  EXPECT_EQ(sheet.rows % 3, 2);
  EXPECT_GT(sheet.rows, 3 * 128);
  EXPECT_THROW(write_contact_sheet(reader, dir / "x.png", {.samples = 0}), ConfigError);
  EXPECT_THROW(write_contact_sheet(reader, dir / "no-such-folder" / "x.png", {}), FileError);
}

}  // namespace
}  // namespace seegrasp::report
