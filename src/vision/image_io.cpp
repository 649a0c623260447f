#include "seegrasp/vision/image_io.hpp"

#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {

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

cv::Mat read_image_bgr(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  const std::string bytes = read_file(path, max_bytes);
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat image = cv::imdecode(raw, cv::IMREAD_COLOR);
  if (image.empty()) throw FormatError(path.string() + ": not an image OpenCV can decode");
  return image;
}

}  // namespace seegrasp::vision
