#pragma once
// Images as the network takes them: 8-bit, interleaved (HWC), channels in RGB order or one gray
// channel. No OpenCV here; a cv::Mat converts with
//   ImageView{mat.data, mat.rows, mat.cols, mat.channels(), static_cast<std::ptrdiff_t>(mat.step)}
// after cv::cvtColor(..., cv::COLOR_BGR2RGB) (OpenCV decodes to BGR).
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "seegrasp/nn/architecture.hpp"

namespace seegrasp::nn {

struct ImageView {
  const std::uint8_t* data = nullptr;  // first pixel of the top row
  int height = 0;                      // pixels
  int width = 0;                       // pixels
  int channels = 0;                    // 1 (gray) or 3 (R, G, B)
  std::ptrdiff_t row_stride = 0;       // bytes between rows; 0 = width * channels (packed)

  std::ptrdiff_t stride() const {
    return row_stride != 0 ? row_stride : std::ptrdiff_t{width} * channels;
  }
};

// Per-channel normalisation applied after scaling to [0, 1]: x = (v / 255 - mean[c]) / std[c].
// Only the first `channels` entries are used. The default is the identity (x = v / 255).
// Stored in the model file (metadata "input_mean", "input_std").
struct InputNormalization {
  std::array<float, 3> mean = {0.0f, 0.0f, 0.0f};
  std::array<float, 3> std = {1.0f, 1.0f, 1.0f};

  // Throws ConfigError: mean finite, std finite and > 0.
  void validate() const;
  bool is_identity() const;
  bool operator==(const InputNormalization&) const = default;
};

// Empty if `image` fits a network input of `size` x `size` in `format`; otherwise the reason,
// e.g. "image is 640x480 with 3 channels, expected 224x224 with 1 channel (gray)".
std::string check_image(const ImageView& image, int size, PixelFormat format);

// Converts an image to the network's planar float input (CHW, channels * height * width values).
// Throws ConfigError (naming `what`, e.g. the file) when check_image() fails or `out` has the
// wrong size. Allocates nothing.
void image_to_input(const ImageView& image, int size, PixelFormat format,
                    const InputNormalization& normalization, std::span<float> out,
                    std::string_view what = "image");

}  // namespace seegrasp::nn
