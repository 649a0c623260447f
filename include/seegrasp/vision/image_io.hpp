#pragma once
// Lossless image files for people to look at (the render command, contact sheets) and for real
// photos given to the segmenter. PNG only on output: lossy formats change pixel values, and the
// network must see exactly what it was trained on.
#include <filesystem>
#include <opencv2/core.hpp>

namespace seegrasp::vision {

// Writes `image` (CV_8UC1 gray, CV_8UC3 in BGR order, or CV_8UC4 BGRA) as PNG, atomically
// (temporary file + rename; see core/atomic_file.hpp). Throws ConfigError for an empty image or
// an unsupported type, FileError naming the path if it cannot be written.
void write_png(const std::filesystem::path& path, const cv::Mat& image);

// Reads an image file as 8-bit BGR (CV_8UC3). Throws FileError naming the path if it cannot be
// read or is larger than `max_bytes`, FormatError if OpenCV cannot decode it.
cv::Mat read_image_bgr(const std::filesystem::path& path,
                       std::uintmax_t max_bytes = std::uintmax_t{256} << 20);

}  // namespace seegrasp::vision
