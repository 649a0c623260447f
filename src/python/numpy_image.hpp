#pragma once
// 8-bit images from numpy arrays, without a copy where the array's layout allows it.
//
// Accepted: dtype uint8, shape (H, W) (one channel) or (H, W, C) with C = 1 or 3, any row stride
// (a slice of a larger frame), pixels packed within a row (column stride C, channel stride 1).
// Anything else with a usable shape is copied into a packed buffer first; a BGR image for an RGB
// consumer is copied with its channels reordered. Other dtypes and shapes are refused with
// seegrasp.ConfigError naming `what` and the array's dtype or shape.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <string_view>
#include <vector>

#include "seegrasp/nn/image.hpp"

namespace seegrasp::python {

enum class ChannelOrder { Rgb, Bgr };

// "rgb" | "bgr"; ConfigError naming `where` otherwise.
ChannelOrder parse_channel_order(std::string_view name, std::string_view where);

struct NumpyImage {
  nn::ImageView view;                // into the array, or into `packed`
  std::vector<std::uint8_t> packed;  // the copy, when one was needed
  bool copied() const { return !packed.empty(); }
};

// The image as RGB (or gray) pixels: a 3-channel BGR image (`order` Bgr) is reordered.
// `array` must outlive the result's view.
NumpyImage image_from_numpy(const pybind11::array& array, std::string_view what,
                            ChannelOrder order = ChannelOrder::Rgb);

// A cv::Mat header over the array's pixels (CV_8UC1 or CV_8UC3, channels as they are), or over
// `storage` when the layout needed a copy. `array` and `storage` must outlive the Mat.
cv::Mat mat_from_numpy(const pybind11::array& array, std::string_view what,
                       std::vector<std::uint8_t>& storage);

}  // namespace seegrasp::python
