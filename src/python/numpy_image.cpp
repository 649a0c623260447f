#include "numpy_image.hpp"

#include <cstring>
#include <string>

#include "errors.hpp"

namespace py = pybind11;

namespace seegrasp::python {
namespace {

struct Shape {
  py::ssize_t height = 0, width = 0, channels = 0;
  py::ssize_t row_stride = 0, column_stride = 0, channel_stride = 1;
};

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

Shape checked_shape(const py::array& a, std::string_view what) {
  if (!a.dtype().is(py::dtype::of<std::uint8_t>())) {
    throw_config_error(std::string(what) + " has dtype " + std::string(py::str(a.dtype())) +
                       ": expected uint8 (8-bit pixels)");
  }
  const bool three = a.ndim() == 3;
  if (!(a.ndim() == 2 || (three && (a.shape(2) == 1 || a.shape(2) == 3))) || a.shape(0) < 1 ||
      a.shape(1) < 1) {
    throw_config_error(std::string(what) + " has shape " + shape_text(a) +
                       ": expected (H, W) or (H, W, C) with C = 1 or 3, H and W >= 1");
  }
  Shape s;
  s.height = a.shape(0);
  s.width = a.shape(1);
  s.channels = three ? a.shape(2) : 1;
  s.row_stride = a.strides(0);
  s.column_stride = a.strides(1);
  s.channel_stride = three ? a.strides(2) : 1;
  return s;
}

bool packed_rows(const Shape& s) {
  return s.row_stride >= s.width * s.channels && s.column_stride == s.channels &&
         (s.channels == 1 || s.channel_stride == 1);
}

// Copies pixel by pixel through the strides, reordering B and R when asked.
std::vector<std::uint8_t> pack(const py::array& a, const Shape& s, bool swap_red_blue) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(s.height * s.width * s.channels));
  const auto* base = static_cast<const std::uint8_t*>(a.data());
  std::size_t k = 0;
  for (py::ssize_t y = 0; y < s.height; ++y) {
    for (py::ssize_t x = 0; x < s.width; ++x) {
      const std::uint8_t* p = base + y * s.row_stride + x * s.column_stride;
      for (py::ssize_t c = 0; c < s.channels; ++c) {
        const py::ssize_t from = swap_red_blue ? s.channels - 1 - c : c;
        out[k++] = p[from * s.channel_stride];
      }
    }
  }
  return out;
}

}  // namespace

ChannelOrder parse_channel_order(std::string_view name, std::string_view where) {
  if (name == "rgb") return ChannelOrder::Rgb;
  if (name == "bgr") return ChannelOrder::Bgr;
  throw_config_error(std::string(where) + " = \"" + std::string(name) +
                     "\": expected \"rgb\" or \"bgr\"");
}

NumpyImage image_from_numpy(const py::array& array, std::string_view what, ChannelOrder order) {
  const Shape s = checked_shape(array, what);
  NumpyImage image;
  const bool swap = order == ChannelOrder::Bgr && s.channels == 3;
  if (packed_rows(s) && !swap) {
    image.view = {static_cast<const std::uint8_t*>(array.data()), static_cast<int>(s.height),
                  static_cast<int>(s.width), static_cast<int>(s.channels),
                  static_cast<std::ptrdiff_t>(s.row_stride)};
    return image;
  }
  image.packed = pack(array, s, swap);
  image.view = {image.packed.data(), static_cast<int>(s.height), static_cast<int>(s.width),
                static_cast<int>(s.channels), 0};
  return image;
}

cv::Mat mat_from_numpy(const py::array& array, std::string_view what,
                       std::vector<std::uint8_t>& storage) {
  const Shape s = checked_shape(array, what);
  const int type = s.channels == 1 ? CV_8UC1 : CV_8UC3;
  if (packed_rows(s)) {
    return cv::Mat(static_cast<int>(s.height), static_cast<int>(s.width), type,
                   const_cast<void*>(array.data()), static_cast<std::size_t>(s.row_stride));
  }
  storage = pack(array, s, false);
  return cv::Mat(static_cast<int>(s.height), static_cast<int>(s.width), type, storage.data());
}

}  // namespace seegrasp::python
