#include "seegrasp/vision/image_io.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {
namespace {

constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
// The IEND chunk, which ends every PNG: length 0, type, CRC.
constexpr unsigned char kPngEnd[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};

std::uint32_t big_endian(const unsigned char* p, int bytes) {
  std::uint32_t value = 0;
  for (int i = 0; i < bytes; ++i) value = (value << 8) | p[i];
  return value;
}

int clamp_side(std::uint32_t v) {
  return static_cast<int>(std::min<std::uint32_t>(v, std::numeric_limits<int>::max()));
}

bool is_png(std::string_view bytes) {
  return bytes.size() >= 8 && std::memcmp(bytes.data(), kPngSignature, 8) == 0;
}

// What a JPEG's segments before its first scan say: the size of the first start-of-frame
// segment, and where the first start-of-scan marker is (npos if the walk ends before either).
struct JpegHeader {
  std::optional<cv::Size> size;
  std::size_t scan = std::string_view::npos;
};

JpegHeader walk_jpeg(std::string_view bytes) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t n = bytes.size();
  JpegHeader h;
  if (n < 4 || b[0] != 0xFF || b[1] != 0xD8) return h;
  for (std::size_t i = 2; i < n;) {
    if (b[i] != 0xFF) return h;
    while (i < n && b[i] == 0xFF) ++i;  // fill bytes
    if (i >= n) return h;
    const unsigned marker = b[i++];
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) continue;  // no length
    if (marker == 0xDA) {
      h.scan = i - 1;
      return h;
    }
    if (marker == 0xD9 || i + 2 > n) return h;  // EOI before a scan, or cut
    const std::size_t length = big_endian(b + i, 2);
    if (length < 2) return h;
    // SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC): length, precision, height, width.
    if (!h.size && marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
        marker != 0xCC) {
      if (length < 7 || i + 7 > n) return h;
      h.size = cv::Size(clamp_side(big_endian(b + i + 5, 2)), clamp_side(big_endian(b + i + 3, 2)));
    }
    i += length;
  }
  return h;
}

// A complete file: a PNG ends with its IEND chunk; a JPEG's scan is followed by an end-of-image
// marker (inside entropy-coded data 0xFF is always followed by 0x00 or a restart marker, so the
// first FF D9 after the scan starts is the end).
bool complete(std::string_view bytes) {
  if (is_png(bytes)) {
    return bytes.size() >= 8 + 12 &&
           std::memcmp(bytes.data() + bytes.size() - 12, kPngEnd, 12) == 0;
  }
  const std::size_t scan = walk_jpeg(bytes).scan;
  if (scan == std::string_view::npos) return false;
  for (std::size_t i = scan + 2; i + 1 < bytes.size(); ++i) {
    if (static_cast<unsigned char>(bytes[i]) == 0xFF &&
        static_cast<unsigned char>(bytes[i + 1]) == 0xD9) {
      return true;
    }
  }
  return false;
}

cv::Mat read_checked(const std::filesystem::path& path, int max_side, int flags) {
  const std::string name = path.string();
  const int side = std::clamp(max_side, 1, kMaxImageSide);
  const std::string bytes = read_file(path, kMaxImageFileBytes);
  const std::optional<cv::Size> size = declared_image_size(bytes);
  if (!size) throw FormatError(name + ": not a PNG or JPEG image");
  if (size->width < 1 || size->height < 1 || size->width > side || size->height > side) {
    throw FormatError(name + ": image is " + std::to_string(size->width) + "x" +
                      std::to_string(size->height) + " according to its header, expected sides " +
                      "in [1, " + std::to_string(side) + "]; refused before decoding");
  }
  if (!complete(bytes)) {
    throw FormatError(name + ": the " + std::string(is_png(bytes) ? "PNG" : "JPEG") +
                      " file is truncated (no " +
                      (is_png(bytes) ? "IEND chunk at its end" : "end-of-image marker after its "
                                                                 "scan") +
                      "): refused");
  }
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat image = cv::imdecode(raw, flags);
  if (image.empty()) throw FormatError(name + ": not an image OpenCV can decode");
  if (image.size() != *size) {
    throw FormatError(name + ": decoded as " + std::to_string(image.cols) + "x" +
                      std::to_string(image.rows) + ", but its header says " +
                      std::to_string(size->width) + "x" + std::to_string(size->height));
  }
  return image;
}

}  // namespace

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  const int type = image.type();
  if (image.empty() || (type != CV_8UC1 && type != CV_8UC3 && type != CV_8UC4)) {
    std::ostringstream out;
    out << path.string() << ": cannot write an image of type " << cv::typeToString(type)
        << " and size " << image.cols << "x" << image.rows
        << " as PNG, expected a non-empty CV_8UC1, CV_8UC3 or CV_8UC4 image";
    throw ConfigError(out.str());
  }
  // Encode in memory, then let core write the bytes atomically (temp + fsync + rename).
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw FileError(path.string() + ": PNG encoding failed");
  write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

std::optional<cv::Size> declared_image_size(std::string_view bytes) {
  if (!is_png(bytes)) return walk_jpeg(bytes).size;
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  if (bytes.size() < 24 || std::memcmp(b + 12, "IHDR", 4) != 0) return std::nullopt;
  return cv::Size(clamp_side(big_endian(b + 16, 4)), clamp_side(big_endian(b + 20, 4)));
}

cv::Mat read_image_bgr(const std::filesystem::path& path, int max_side) {
  return read_checked(path, max_side, cv::IMREAD_COLOR);
}

cv::Mat read_image_unchanged(const std::filesystem::path& path, int max_side) {
  return read_checked(path, max_side, cv::IMREAD_UNCHANGED);
}

}  // namespace seegrasp::vision
