// Bounded resources for model files and the images `seegrasp predict` reads: a file
// that claims more memory than it holds is refused with a FormatError naming it, and the heap
// does not grow by what it claims first (tests/support/allocation_tracker.hpp measures the growth).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "allocation_tracker.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/safetensors.hpp"

namespace seegrasp::nn {
namespace {

namespace fs = std::filesystem;
namespace st = safetensors;

constexpr std::uint64_t kSmallGrowth = 256u << 10;  // what a refusal may allocate: 256 KB

class BoundedModelFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("seegrasp-nn-bounded-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& bytes) const {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }

  // The FormatError message of loading `path` with `load`, and the heap growth meanwhile.
  template <typename F>
  std::pair<std::string, std::uint64_t> refusal(F&& load) {
    const test::HeapPeak peak;
    std::string message;
    try {
      load();
      ADD_FAILURE() << "accepted";
    } catch (const FormatError& e) {
      message = e.what();
    }
    return {message, peak.growth()};
  }

  fs::path dir_;
};

std::string prefixed(const std::string& json, const std::string& buffer = "") {
  std::string file(8, '\0');
  std::uint64_t n = json.size();
  for (int i = 0; i < 8; ++i) file[i] = static_cast<char>((n >> (8 * i)) & 0xff);
  return file + json + buffer;
}

TEST_F(BoundedModelFiles, TheTrackerSeesAllocations) {
  EXPECT_TRUE(test::allocation_tracking_available());
  const test::HeapPeak peak;
  { std::vector<char> block(8u << 20, 1); }
  EXPECT_GE(peak.growth(), 8u << 20);
}

TEST_F(BoundedModelFiles, AHeaderLongerThanTheFileIsRefusedBeforeItIsRead) {
  // The prefix claims a 99 MB header in a 1 KB file, then a 2^63-byte one.
  std::string file = prefixed(std::string(1016, ' '));
  const std::uint64_t claims[] = {99'000'000, std::uint64_t{1} << 63};
  for (const std::uint64_t claim : claims) {
    for (int i = 0; i < 8; ++i) file[i] = static_cast<char>((claim >> (8 * i)) & 0xff);
    const fs::path path = write("long_header.safetensors", file);
    for (const bool through_model : {false, true}) {
      const auto [message, growth] = refusal([&] {
        if (through_model)
          (void)load_model(path);
        else
          (void)st::Reader::open(path);
      });
      EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
      EXPECT_TRUE(message.find("runs past the end of the file") != std::string::npos ||
                  message.find("exceeds the limit of 100000000 bytes") != std::string::npos)
          << message;
      EXPECT_LT(growth, kSmallGrowth) << message;
    }
  }
}

TEST_F(BoundedModelFiles, ATensorClaimingTerabytesIsRefusedWithoutReadingIt) {
  // Shape and offsets agree (2^42 floats, 16 TiB), but the buffer holds 8 bytes.
  const std::string json =
      R"({"w":{"dtype":"F32","shape":[1048576,4194304],"data_offsets":[0,17592186044416]}})";
  const fs::path path = write("huge_tensor.safetensors", prefixed(json, std::string(8, '\0')));
  const auto [message, growth] = refusal([&] { (void)load_model(path); });
  EXPECT_NE(message.find("tensor \"w\": data_offsets [0, 17592186044416] end past the 8-byte "
                         "buffer"),
            std::string::npos)
      << message;
  EXPECT_LT(growth, kSmallGrowth);
}

TEST_F(BoundedModelFiles, MetadataClaimingAHugeNetworkIsRefusedBeforeItsWeightsAreAllocated) {
  // A valid small model whose metadata is edited to claim width x4 and a 16-layer head of 65536
  // units: about 7e10 parameters (280 GB as float32) from a file of a few hundred kilobytes.
  const Architecture small{.input_size = 64,
                           .pixel_format = PixelFormat::Gray,
                           .width_multiplier = 0.125,
                           .head_hidden = {16, 8}};
  const Model model = Model::random(small, 3);
  auto metadata = model_metadata(model);
  std::vector<st::TensorToWrite> tensors;
  for (const auto& t : model.weights.tensors()) {
    tensors.push_back({t.name, {t.shape.begin(), t.shape.end()}, t.span()});
  }
  const fs::path honest = dir_ / "honest.safetensors";
  st::write(honest, tensors, metadata);
  EXPECT_NO_THROW((void)load_model(honest));

  metadata["width_multiplier"] = "4";
  std::string head;
  for (int i = 0; i < 16; ++i) head.append(i ? "," : "").append("65536");
  // Built with append(): "[" + head + "]" draws a GCC 12 -Wrestrict false positive at -O2.
  std::string list = "[";
  list.append(head).append("]");
  metadata["head_hidden"] = list;
  const fs::path liar = dir_ / "liar.safetensors";
  st::write(liar, tensors, metadata);
  const auto [message, growth] = refusal([&] { (void)load_model(liar); });
  EXPECT_EQ(message.rfind(liar.string() + ": ", 0), 0u) << message;
  EXPECT_NE(message.find("parameters for the architecture in its metadata need at least"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("bytes of tensor data, but the file holds"), std::string::npos);
  EXPECT_LT(growth, 4 * fs::file_size(liar)) << message;
}

#ifdef SEEGRASP_CLI
// `seegrasp predict` with images whose headers claim huge sizes: refused from the header, before
// OpenCV decodes (and allocates for) them.
class PredictBounds : public BoundedModelFiles {
 protected:
  std::string predict(const fs::path& current, const fs::path& target) {
    const Model model = Model::random(Architecture::quick(), 1);
    const fs::path path = dir_ / "model.safetensors";
    save_model(model, path);
    const std::string command = std::string(SEEGRASP_CLI) + " predict --threads 1 --model " +
                                path.string() + " --current " + current.string() + " --target " +
                                target.string() + " 2>&1; echo rc=$?";
    std::string out;
    FILE* pipe = popen(command.c_str(), "r");
    char buffer[4096];
    while (pipe != nullptr && fgets(buffer, sizeof buffer, pipe)) out += buffer;
    if (pipe != nullptr) pclose(pipe);
    return out;
  }

  static std::string be32(std::uint32_t v) {
    return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
            static_cast<char>(v)};
  }
  // A PNG signature and IHDR (8-bit RGB) claiming width x height, then a few bytes of "data".
  static std::string png_header(std::uint32_t width, std::uint32_t height) {
    std::string png = "\x89PNG\r\n\x1a\n";
    png += be32(13) + "IHDR" + be32(width) + be32(height) + std::string("\x08\x02\0\0\0", 5);
    png += be32(0);                                     // CRC (never reached)
    png += be32(4) + "IDAT" + std::string(8, '\x11');  // a token of image data
    return png + be32(0) + "IEND" + be32(0);
  }
  // SOI, an APP0 segment, then a baseline SOF0 claiming width x height.
  static std::string jpeg_header(std::uint16_t width, std::uint16_t height) {
    std::string jpg = "\xFF\xD8\xFF\xE0";
    jpg += std::string("\x00\x10JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00", 16);
    jpg += "\xFF\xC0";
    jpg += std::string("\x00\x0B\x08", 3) + static_cast<char>(height >> 8) +
           static_cast<char>(height & 0xff) + static_cast<char>(width >> 8) +
           static_cast<char>(width & 0xff) + std::string("\x01\x01\x11\x00", 4);
    return jpg + "\xFF\xD9";
  }
};

TEST_F(PredictBounds, APngHeaderClaiming50000By50000PixelsIsRefusedBeforeDecoding) {
  const fs::path big = write("big.png", png_header(50000, 50000));
  const std::string out = predict(big, big);
  EXPECT_NE(out.find(big.string() +
                     ": image is 50000x50000 according to its header, expected sides in [1, 1024]"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("refused before decoding"), std::string::npos) << out;
  EXPECT_NE(out.find("rc=1"), std::string::npos) << out;
  // Under OpenCV's own 2^30-pixel limit, so OpenCV alone would allocate 2.7 GB for it.
  const fs::path wide = write("wide.png", png_header(30000, 30000));
  EXPECT_NE(predict(wide, wide).find("image is 30000x30000 according to its header"),
            std::string::npos);
  // A JPEG frame header claiming 60000 x 60000.
  const fs::path jpeg = write("big.jpg", jpeg_header(60000, 60000));
  EXPECT_NE(predict(jpeg, jpeg).find("big.jpg: image is 60000x60000 according to its header"),
            std::string::npos);
}

TEST_F(PredictBounds, OtherFormatsAndTruncatedHeadersAreRefusedByName) {
  const fs::path bmp = write("image.bmp", "BM" + std::string(60, '\0'));
  EXPECT_NE(predict(bmp, bmp).find("image.bmp: not a PNG or JPEG image"), std::string::npos);
  const fs::path cut = write("cut.png", png_header(96, 96).substr(0, 20));
  EXPECT_NE(predict(cut, cut).find("cut.png: not a PNG or JPEG image"), std::string::npos);
  // A header of the right size and nothing after it: refused as truncated before decoding.
  const fs::path fake = write("fake.png", png_header(96, 96));
  EXPECT_NE(predict(fake, fake).find("fake.png: the PNG file is truncated"), std::string::npos);
  // ... and with an IEND chunk but no image data: OpenCV cannot decode it.
  const std::string iend("\0\0\0\0IEND\xAE\x42\x60\x82", 12);
  const fs::path hollow = write("hollow.png", png_header(96, 96) + iend);
  EXPECT_NE(predict(hollow, hollow).find("hollow.png: not an image OpenCV can decode"),
            std::string::npos);
}
#endif

}  // namespace
}  // namespace seegrasp::nn
