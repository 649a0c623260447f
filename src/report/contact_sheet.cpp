#include "seegrasp/report/contact_sheet.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/sample_index.hpp"
#include "seegrasp/vision/image_io.hpp"

namespace seegrasp::report {
namespace {

using dataset::demo_name;
using dataset::DemoInfo;
using dataset::ImageFormat;
using dataset::kActionDim;
using dataset::Reader;
using dataset::SampleIndex;
using dataset::SampleRef;

constexpr int kLineHeight = 14;  // pixels per text line at kFontScale
constexpr double kFontScale = 0.38;
constexpr int kLines = 3;

// One tile: the image scaled up by an integer factor (nearest neighbour, so pixels stay
// honest) above a band of text lines.
cv::Mat make_tile(const std::uint8_t* pixels, const ImageFormat& format, int scale,
                  const std::vector<std::string>& lines) {
  const cv::Mat image(format.height, format.width, format.channels == 3 ? CV_8UC3 : CV_8UC1,
                      const_cast<std::uint8_t*>(pixels));
  cv::Mat bgr;
  cv::cvtColor(image, bgr, format.channels == 3 ? cv::COLOR_RGB2BGR : cv::COLOR_GRAY2BGR);
  cv::Mat scaled;
  cv::resize(bgr, scaled, cv::Size(format.width * scale, format.height * scale), 0, 0,
             cv::INTER_NEAREST);
  cv::Mat tile(scaled.rows + kLines * kLineHeight + 4, scaled.cols, CV_8UC3,
               cv::Scalar(40, 40, 40));
  scaled.copyTo(tile(cv::Rect(0, 0, scaled.cols, scaled.rows)));
  for (std::size_t i = 0; i < lines.size() && i < static_cast<std::size_t>(kLines); ++i) {
    cv::putText(tile, lines[i], cv::Point(3, scaled.rows + kLineHeight * static_cast<int>(i + 1)),
                cv::FONT_HERSHEY_SIMPLEX, kFontScale, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  }
  return tile;
}

std::string label_pair(const std::string& a, float va, const std::string& b, float vb) {
  char text[96];
  std::snprintf(text, sizeof text, "%s %.2f  %s %.2f", a.c_str(), va, b.c_str(), vb);
  return text;
}

}  // namespace

void ContactSheetOptions::validate() const {
  check::in_range("ContactSheetOptions", "samples", samples, 1, 4096);
  check::in_range("ContactSheetOptions", "min_tile", min_tile, 1, 2048);
  check::in_range("ContactSheetOptions", "columns", columns, 0, 4096);
}

void write_contact_sheet(const Reader& reader, const std::filesystem::path& png,
                         const ContactSheetOptions& options) {
  options.validate();
  const ImageFormat format = reader.image_format();
  std::vector<std::uint32_t> all_demos;
  for (const DemoInfo& d : reader.demos()) all_demos.push_back(d.demo);
  const SampleIndex index(reader, all_demos);
  const auto count = static_cast<std::size_t>(
      std::min<std::uint64_t>(static_cast<std::uint64_t>(options.samples), index.size()));

  std::vector<SampleRef> refs(count);
  for (std::size_t k = 0; k < count; ++k) {
    // Evenly spread over the file, the same every time.
    const auto position = static_cast<std::uint64_t>(
        (static_cast<double>(k) + 0.5) * static_cast<double>(index.size()) / double(count));
    refs[k] = index[std::min<std::uint64_t>(position, index.size() - 1)];
  }
  std::vector<std::uint8_t> images(count * format.bytes());
  std::vector<float> labels(count * kActionDim);
  reader.read_samples(refs, images, labels);
  std::vector<std::uint8_t> target(format.bytes());
  reader.read_target_image(all_demos.front(), target);

  const int scale = std::max(1, (options.min_tile + std::max(format.width, format.height) - 1) /
                                    std::max(format.width, format.height));
  const auto& names = reader.action_names();
  std::vector<cv::Mat> tiles;
  tiles.push_back(make_tile(target.data(), format, scale, {"target", reader.demos().front().name}));
  for (std::size_t k = 0; k < count; ++k) {
    const float* l = labels.data() + k * kActionDim;
    tiles.push_back(make_tile(
        images.data() + k * format.bytes(), format, scale,
        {demo_name(refs[k].demo) + " #" + std::to_string(refs[k].index),
         label_pair(names[0], l[0], names[1], l[1]), label_pair(names[2], l[2], names[3], l[3])}));
  }

  const int n = static_cast<int>(tiles.size());
  const int columns = options.columns > 0
                          ? std::min(options.columns, n)
                          : static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + columns - 1) / columns;
  const int gap = 2;
  const int tw = tiles[0].cols;
  const int th = tiles[0].rows;
  cv::Mat sheet(rows * (th + gap) + gap, columns * (tw + gap) + gap, CV_8UC3,
                cv::Scalar(90, 90, 90));
  for (int i = 0; i < n; ++i) {
    const int x = gap + (i % columns) * (tw + gap);
    const int y = gap + (i / columns) * (th + gap);
    tiles[static_cast<std::size_t>(i)].copyTo(sheet(cv::Rect(x, y, tw, th)));
  }
  vision::write_png(png, sheet);
}

}  // namespace seegrasp::report
