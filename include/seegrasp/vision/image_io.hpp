#pragma once
// Image files: PNG out, for people to look at (the render command, contact sheets); PNG and JPEG
// in, for real photos given to the segmenter, the servo bench test and `seegrasp predict`. PNG
// only on output: lossy formats change pixel values, and the network must see exactly what it was
// trained on.
//
// Every file read here is treated as hostile, with one set of limits (kMaxImageFileBytes,
// kMaxImageSide): the whole file is read (regular files only, at most 64 MB), the size its header
// declares is checked before anything is decoded (a 1 KB JPEG claiming 20000 x 20000 px costs
// nothing), the file must be complete (a JPEG's end-of-image marker after its scan, a PNG's IEND
// chunk: a truncated file is refused instead of being decoded into a half-grey picture), and the
// decoded image must have the declared size.
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string_view>

namespace seegrasp::vision {

inline constexpr std::uintmax_t kMaxImageFileBytes = std::uintmax_t{64} << 20;
inline constexpr int kMaxImageSide = 8192;  // px, either side: 192 MB as BGR at most

// Writes `image` (CV_8UC1 gray, CV_8UC3 in BGR order, or CV_8UC4 BGRA) as PNG, atomically
// (temporary file + rename; see core/atomic_file.hpp). Throws ConfigError for an empty image or
// an unsupported type, FileError naming the path if it cannot be written.
void write_png(const std::filesystem::path& path, const cv::Mat& image);

// The width and height a PNG or JPEG declares in its header, read without decoding (PNG: the
// IHDR chunk, which must come first; JPEG: the first start-of-frame segment, after walking the
// segments before it). std::nullopt for another format or a header too short to tell.
std::optional<cv::Size> declared_image_size(std::string_view bytes);

// Reads a PNG or JPEG file as 8-bit BGR (CV_8UC3), or unchanged (IMREAD_UNCHANGED: gray, BGR or
// BGRA, any depth) with `unchanged`. `max_side` (<= kMaxImageSide) bounds the declared size.
// Throws FileError naming the path if it cannot be read, is not a regular file or is larger than
// kMaxImageFileBytes; FormatError naming the path for another format, a declared size outside
// [1, max_side], a truncated file, data OpenCV cannot decode, or a decoded size other than the
// declared one.
cv::Mat read_image_bgr(const std::filesystem::path& path, int max_side = kMaxImageSide);
cv::Mat read_image_unchanged(const std::filesystem::path& path, int max_side = kMaxImageSide);

}  // namespace seegrasp::vision
