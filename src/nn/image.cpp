#include "seegrasp/nn/image.hpp"

#include <cmath>
#include <string>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::nn {

void InputNormalization::validate() const {
  for (int c = 0; c < 3; ++c) {
    const std::string index = "[" + std::to_string(c) + "]";
    check::finite("input_normalization", "mean" + index, mean[c]);
    check::positive("input_normalization", "std" + index, std[c]);
  }
}

bool InputNormalization::is_identity() const { return *this == InputNormalization{}; }

std::string check_image(const ImageView& image, int size, PixelFormat format) {
  const int channels = channel_count(format);
  const bool fits =
      image.data != nullptr && image.height == size && image.width == size &&
      image.channels == channels &&
      (image.row_stride == 0 || image.row_stride >= std::ptrdiff_t{image.width} * image.channels);
  if (fits) return {};  // the hot path builds no string
  const auto describe = [](int h, int w, int c) {
    return std::to_string(w) + "x" + std::to_string(h) + " with " + std::to_string(c) +
           (c == 1 ? " channel" : " channels");
  };
  const std::string expected = "expected " + describe(size, size, channels) + " (" +
                               std::string(pixel_format_name(format)) + ", 8-bit)";
  if (image.data == nullptr) return "image has no data; " + expected;
  if (image.height != size || image.width != size || image.channels != channels) {
    return "image is " + describe(image.height, image.width, image.channels) + ", " + expected;
  }
  return "image row stride " + std::to_string(image.row_stride) + " bytes is shorter than a row";
}

void image_to_input(const ImageView& image, int size, PixelFormat format,
                    const InputNormalization& normalization, std::span<float> out,
                    std::string_view what) {
  if (const std::string problem = check_image(image, size, format); !problem.empty()) {
    throw ConfigError(std::string(what) + ": " + problem);
  }
  const int channels = channel_count(format);
  const std::size_t plane = std::size_t(size) * size;
  if (out.size() != plane * channels) {
    throw ConfigError(std::string(what) + ": input buffer holds " + std::to_string(out.size()) +
                      " floats, expected " + std::to_string(plane * channels));
  }
  // (v / 255 - mean) / std folded into one multiply-add per pixel (constants in double); this
  // differs from PyTorch's two-step float arithmetic by at most a couple of ulps.
  for (int c = 0; c < channels; ++c) {
    const double s = normalization.std[c];
    const float scale = static_cast<float>(1.0 / (255.0 * s));
    const float offset = static_cast<float>(-normalization.mean[c] / s);
    float* dst = out.data() + plane * c;
    for (int y = 0; y < size; ++y) {
      const std::uint8_t* row = image.data + image.stride() * y + c;
      float* d = dst + std::size_t(y) * size;
      for (int x = 0; x < size; ++x) d[x] = static_cast<float>(row[x * channels]) * scale + offset;
    }
  }
}

}  // namespace seegrasp::nn
