// `seegrasp predict`: the network on one image pair, read from PNG or JPEG files with OpenCV.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "command.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::cli {
namespace {

struct PredictOptions {
  std::filesystem::path model, current, target;
  int threads = 0;
};

// Image files are read whole (at most 64 MB) and their PNG or JPEG header is checked before
// anything is decoded: a file of a few hundred bytes whose header claims 50 000 x 50 000 pixels is
// refused without OpenCV allocating for it. No model takes more than kMaxInputSize pixels a side.
constexpr std::uintmax_t kMaxImageFileBytes = std::uintmax_t{64} << 20;

std::uint32_t big_endian(const unsigned char* p, int bytes) {
  std::uint32_t value = 0;
  for (int i = 0; i < bytes; ++i) value = (value << 8) | p[i];
  return value;
}

// The width and height a PNG or JPEG declares in its header, read without decoding (PNG: the
// IHDR chunk, which libpng requires first; JPEG: the first start-of-frame segment, after walking
// the segments before it). std::nullopt for another format or a header too short to tell.
std::optional<cv::Size> encoded_image_size(std::string_view bytes) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t n = bytes.size();
  const auto side = [](std::uint32_t v) {
    return static_cast<int>(std::min<std::uint32_t>(v, std::numeric_limits<int>::max()));
  };
  static constexpr unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n >= 8 && std::memcmp(b, kPng, 8) == 0) {
    if (n < 24 || std::memcmp(b + 12, "IHDR", 4) != 0) return std::nullopt;
    return cv::Size(side(big_endian(b + 16, 4)), side(big_endian(b + 20, 4)));
  }
  if (n < 4 || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt;
  for (std::size_t i = 2; i < n;) {
    if (b[i] != 0xFF) return std::nullopt;
    while (i < n && b[i] == 0xFF) ++i;  // fill bytes
    if (i >= n) return std::nullopt;
    const unsigned marker = b[i++];
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) continue;  // no length
    if (marker == 0xD9 || marker == 0xDA || i + 2 > n) return std::nullopt;  // EOI, SOS: no frame
    const std::size_t length = big_endian(b + i, 2);
    if (length < 2) return std::nullopt;
    // SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC): length, precision, height, width.
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
      if (length < 7 || i + 7 > n) return std::nullopt;
      return cv::Size(side(big_endian(b + i + 5, 2)), side(big_endian(b + i + 3, 2)));
    }
    i += length;
  }
  return std::nullopt;
}

struct ImageFile {
  std::filesystem::path path;
  std::string bytes;
  cv::Size size;  // px, from the header
};

ImageFile open_image(const std::filesystem::path& path) {
  ImageFile f{path, read_file(path, kMaxImageFileBytes), {}};
  const std::optional<cv::Size> size = encoded_image_size(f.bytes);
  if (!size) throw FormatError(path.string() + ": not a PNG or JPEG image");
  f.size = *size;
  if (f.size.width < 1 || f.size.height < 1 || f.size.width > nn::kMaxInputSize ||
      f.size.height > nn::kMaxInputSize) {
    throw FormatError(path.string() + ": image is " + std::to_string(f.size.width) + "x" +
                      std::to_string(f.size.height) + " according to its header, expected sides " +
                      "in [1, " + std::to_string(nn::kMaxInputSize) +
                      "] (the largest model input); refused before decoding");
  }
  return f;
}

// Decodes an 8-bit image and converts it to the model's pixel format (OpenCV decodes to BGR).
// `size` 0 accepts any size (the model does not record one).
cv::Mat read_image(const ImageFile& file, nn::PixelFormat format, int size) {
  const std::string name = file.path.string();
  if (size != 0 && (file.size.height != size || file.size.width != size)) {
    throw FormatError(name + ": image is " + std::to_string(file.size.width) + "x" +
                      std::to_string(file.size.height) + ", expected " + std::to_string(size) +
                      "x" + std::to_string(size) + " (the model's input size)");
  }
  const cv::Mat bytes(1, static_cast<int>(file.bytes.size()), CV_8UC1,
                      const_cast<char*>(file.bytes.data()));
  const cv::Mat raw = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw FormatError(name + ": not an image OpenCV can decode");
  if (raw.size() != file.size) {
    throw FormatError(name + ": decoded as " + std::to_string(raw.cols) + "x" +
                      std::to_string(raw.rows) + ", but its header says " +
                      std::to_string(file.size.width) + "x" + std::to_string(file.size.height));
  }
  if (raw.depth() != CV_8U) {
    throw FormatError(name + ": image has " + std::to_string(raw.elemSize1() * 8) +
                      "-bit samples, expected 8-bit");
  }
  cv::Mat out;
  const int channels = raw.channels();
  if (format == nn::PixelFormat::Gray) {
    if (channels == 1)
      out = raw;
    else
      cv::cvtColor(raw, out, channels == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  } else {
    if (channels == 1)
      cv::cvtColor(raw, out, cv::COLOR_GRAY2RGB);
    else
      cv::cvtColor(raw, out, channels == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB);
  }
  return out;
}

nn::ImageView view(const cv::Mat& m) {
  return {m.data, m.rows, m.cols, m.channels(), static_cast<std::ptrdiff_t>(m.step)};
}

void run_predict(const PredictOptions& o) {
  // The input size comes from the model's metadata or, for a PyTorch-written file, from the
  // current image (and the target must match it).
  const ImageFile current_file = open_image(o.current);
  const ImageFile target_file = open_image(o.target);
  const cv::Size probe = current_file.size;
  const nn::Model model = nn::load_model(o.model, {.input_size = probe.width});
  const int size = model.architecture.input_size;
  const auto format = model.architecture.pixel_format;
  if (probe.height != probe.width) {
    throw FormatError(o.current.string() + ": image is " + std::to_string(probe.width) + "x" +
                      std::to_string(probe.height) + ", expected a square image of " +
                      std::to_string(size) + "x" + std::to_string(size));
  }
  const cv::Mat current = read_image(current_file, format, size);
  const cv::Mat target = read_image(target_file, format, size);
  nn::InferenceSession session(model, {.threads = o.threads});
  session.set_target(view(target), o.target.string());
  const nn::RawOutput raw = session.predict(view(current), o.current.string());
  nlohmann::json out;
  out["raw"] = raw;
  if (model.label_normalization) {
    const auto c = model.label_normalization->to_physical(raw);
    out["command"] = {{"vx", c[0]}, {"vy", c[1]}, {"vz", c[2]}, {"width", c[3]}};
  }
  std::cout << out.dump() << "\n";
}

}  // namespace

void add_predict_command(CLI::App& app) {
  auto options = std::make_shared<PredictOptions>();
  auto* cmd = app.add_subcommand(
      "predict",
      "Run the network on one image pair and print JSON: {\"raw\": [vx, vy, vz, width]} (the 4 "
      "normalised outputs) and, when the model records its label normalisation, \"command\": "
      "{vx, vy, vz in m/s (camera frame), width in the dataset's unit}. Images must have the "
      "model's input size; they are converted to its pixel format (gray or RGB).");
  cmd->add_option("--model", options->model, "Model file (.safetensors)")->required();
  cmd->add_option("--current", options->current,
                  "Current camera image (PNG or JPEG, 8-bit, at most 64 MB; its header's size is "
                  "checked before decoding)")
      ->required();
  cmd->add_option("--target", options->target, "Target image (PNG or JPEG, 8-bit)")->required();
  cmd->add_option("--threads", options->threads, "OpenMP threads; 0 = all cores")
      ->default_val(0)
      ->check(CLI::Range(0, 256));
  cmd->callback([options] { run_predict(*options); });
}

}  // namespace seegrasp::cli
