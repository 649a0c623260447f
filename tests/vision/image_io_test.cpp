// Image files from outside: every reader checks the declared size before decoding, and refuses
// truncated files instead of decoding them into half-grey pictures. The JPEG is one of
// opencv-doc's sample photos (installed by tools/install_deps.sh ci).
#include "seegrasp/vision/image_io.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "allocation_tracker.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {
namespace {
namespace fs = std::filesystem;

const fs::path kPhoto = "/usr/share/doc/opencv-doc/examples/data/HappyFish.jpg";

fs::path scratch() {
  const fs::path dir = fs::path(SEEGRASP_BINARY_DIR) / "tests" / "vision_image_files";
  fs::create_directories(dir);
  return dir;
}

std::string refusal(const fs::path& path) {
  try {
    read_image_bgr(path);
  } catch (const FormatError& e) {
    return e.what();
  }
  return "accepted";
}

// The offset of a JPEG's first start-of-frame segment's height field.
std::size_t sof_height_at(const std::string& jpeg) {
  for (std::size_t i = 2; i + 9 < jpeg.size();) {
    const auto marker = static_cast<unsigned char>(jpeg[i + 1]);
    const std::size_t length = (static_cast<unsigned char>(jpeg[i + 2]) << 8) |
                               static_cast<unsigned char>(jpeg[i + 3]);
    if (marker >= 0xC0 && marker <= 0xC2) return i + 5;
    i += 2 + length;
  }
  return std::string::npos;
}

class ImageFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kPhoto)) GTEST_SKIP() << kPhoto << " missing (tools/install_deps.sh ci)";
    jpeg_ = read_file(kPhoto, 64 << 20);
  }
  std::string jpeg_;
  fs::path dir_ = scratch();
};

TEST_F(ImageFiles, ReadsACompleteJpegAndPngWithTheirDeclaredSize) {
  const cv::Mat photo = read_image_bgr(kPhoto);
  EXPECT_EQ(declared_image_size(jpeg_), photo.size());
  write_png(dir_ / "fish.png", photo);
  EXPECT_EQ(read_image_bgr(dir_ / "fish.png").size(), photo.size());
  EXPECT_EQ(read_image_unchanged(dir_ / "fish.png").channels(), 3);
}

// A 1 KB header claiming 20000 x 20000 px used to cost 5 GB and 20 s in `seegrasp servo`.
TEST_F(ImageFiles, RefusesADeclaredSizeBeyondTheLimitBeforeDecoding) {
  std::string bomb = jpeg_;
  const std::size_t at = sof_height_at(bomb);
  ASSERT_NE(at, std::string::npos);
  for (const std::size_t field : {at, at + 2}) {  // height, then width: 20000 = 0x4E20
    bomb[field] = static_cast<char>(0x4E);
    bomb[field + 1] = static_cast<char>(0x20);
  }
  write_file_atomically(dir_ / "bomb.jpg", bomb);
  const test::HeapPeak peak;
  const std::string m = refusal(dir_ / "bomb.jpg");
  EXPECT_NE(m.find("bomb.jpg: image is 20000x20000 according to its header, expected sides in "
                   "[1, 8192]; refused before decoding"),
            std::string::npos)
      << m;
  if (test::allocation_tracking_available()) {
    EXPECT_LT(peak.growth(), std::uint64_t{8} << 20);  // the file, not the pixels
  }
  // A smaller limit for a caller that knows better (predict: the largest model input).
  try {
    read_image_bgr(kPhoto, 100);
    ADD_FAILURE() << "accepted above max_side";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("expected sides in [1, 100]"), std::string::npos);
  }
}

// A truncated JPEG decoded to a picture with a grey bottom and gave a prediction, no warning.
TEST_F(ImageFiles, RefusesTruncatedFiles) {
  for (const double keep : {0.3, 0.9, 0.999}) {
    write_file_atomically(dir_ / "cut.jpg",
                          jpeg_.substr(0, static_cast<std::size_t>(jpeg_.size() * keep)));
    EXPECT_NE(refusal(dir_ / "cut.jpg").find("the JPEG file is truncated"), std::string::npos)
        << keep;
  }
  write_png(dir_ / "whole.png", read_image_bgr(kPhoto));
  const std::string png = read_file(dir_ / "whole.png", 64 << 20);
  write_file_atomically(dir_ / "cut.png", png.substr(0, png.size() - 20));
  EXPECT_NE(refusal(dir_ / "cut.png").find("the PNG file is truncated"), std::string::npos);
  write_file_atomically(dir_ / "text.png", "not an image at all");
  EXPECT_NE(refusal(dir_ / "text.png").find("not a PNG or JPEG image"), std::string::npos);
}

TEST_F(ImageFiles, RefusesWhatIsNotARegularFile) {
  EXPECT_THROW(read_image_bgr(dir_), FileError);
  EXPECT_THROW(read_image_bgr("/dev/zero"), FileError);
}

}  // namespace
}  // namespace seegrasp::vision
