#include "branch.hpp"

#include <algorithm>
#include <cstring>
#include <string>

#include "seegrasp/core/error.hpp"

namespace seegrasp::nn::detail {

BranchLayout::BranchLayout(const Architecture& a) {
  static constexpr int kKernel[kConvLayers] = {11, 5, 3, 3, 3};
  static constexpr int kStride[kConvLayers] = {4, 1, 1, 1, 1};
  static constexpr int kPadding[kConvLayers] = {2, 2, 1, 1, 1};
  const auto channels = a.branch_channels();
  int c = a.input_channels(), side = a.input_size;
  for (int i = 0; i < kConvLayers; ++i) {
    conv[i] = layers::ConvShape{.in_channels = c,
                                .in_height = side,
                                .in_width = side,
                                .out_channels = channels[i],
                                .kernel = kKernel[i],
                                .stride = kStride[i],
                                .padding = kPadding[i]};
    c = channels[i];
    side = conv[i].out_height();
    if (pool_after(i)) {
      pool[pool_index(i)] = layers::PoolShape{.channels = c, .in_height = side, .in_width = side};
      side = pool[pool_index(i)].out_height();
    }
  }
  average = layers::AdaptivePoolShape{.channels = c, .in_height = side, .in_width = side};
  feature_size = static_cast<int>(average.output_size());
}

void load_image_hwc(const ImageView& image, int input_size, PixelFormat format,
                    const InputNormalization& normalization, const HwcMap& map, float* buffer,
                    std::string_view what) {
  if (const std::string problem = check_image(image, input_size, format); !problem.empty()) {
    throw ConfigError(std::string(what) + ": " + problem);
  }
  const int channels = map.channels;
  // The same per-pixel arithmetic as image_to_input(): (v / 255 - mean) / std as one
  // multiply-add with constants computed in double.
  float scale[3], offset[3];
  for (int c = 0; c < channels; ++c) {
    const double s = normalization.std[c];
    scale[c] = static_cast<float>(1.0 / (255.0 * s));
    offset[c] = static_cast<float>(-normalization.mean[c] / s);
  }
  float* origin = buffer + map.origin();
  for (int y = 0; y < input_size; ++y) {
    const std::uint8_t* src = image.data + image.stride() * y;
    float* dst = origin + std::size_t(y) * map.row_floats();
    for (int x = 0; x < input_size; ++x) {
      for (int c = 0; c < channels; ++c) {
        dst[x * channels + c] = static_cast<float>(src[x * channels + c]) * scale[c] + offset[c];
      }
    }
  }
}

namespace {

// f(oy, ox, y0, y1, x0, x1) for every output bin of the adaptive average, in row-major order.
template <typename F>
void for_each_bin(const layers::AdaptivePoolShape& a, F&& f) {
  for (int oy = 0; oy < a.out_height; ++oy) {
    const int y0 = layers::adaptive_bin_begin(oy, a.in_height, a.out_height);
    const int y1 = layers::adaptive_bin_end(oy, a.in_height, a.out_height);
    for (int ox = 0; ox < a.out_width; ++ox) {
      f(oy, ox, y0, y1, layers::adaptive_bin_begin(ox, a.in_width, a.out_width),
        layers::adaptive_bin_end(ox, a.in_width, a.out_width));
    }
  }
}

}  // namespace

void adaptive_average_hwc(const layers::AdaptivePoolShape& a, const float* src, int src_row,
                          float* features, int c_begin, int c_end) {
  for (int ch = c_begin; ch < c_end; ++ch) {
    float* out = features + std::size_t(ch) * a.out_height * a.out_width;
    for_each_bin(a, [&](int oy, int ox, int y0, int y1, int x0, int x1) {
      float sum = 0.0f;
      for (int iy = y0; iy < y1; ++iy) {
        for (int ix = x0; ix < x1; ++ix) {
          sum += src[std::size_t(iy) * src_row + std::size_t(ix) * a.channels + ch];
        }
      }
      out[oy * a.out_width + ox] = sum / static_cast<float>((y1 - y0) * (x1 - x0));
    });
  }
}

void adaptive_average_hwc_backward(const layers::AdaptivePoolShape& a, const float* d_features,
                                   float* dx) {
  std::memset(dx, 0, sizeof(float) * a.input_size());
  for_each_bin(a, [&](int oy, int ox, int y0, int y1, int x0, int x1) {
    const float count = static_cast<float>((y1 - y0) * (x1 - x0));
    for (int iy = y0; iy < y1; ++iy) {
      for (int ix = x0; ix < x1; ++ix) {
        float* pixel = dx + (std::size_t(iy) * a.in_width + ix) * a.channels;
        for (int ch = 0; ch < a.channels; ++ch) {
          pixel[ch] += d_features[(std::size_t(ch) * a.out_height + oy) * a.out_width + ox] / count;
        }
      }
    }
  });
}

Range split(int n, int count, int index, int align) {
  const int units = (n + align - 1) / align;
  const int begin = std::min(n, static_cast<int>(std::int64_t{units} * index / count) * align);
  const int end =
      index + 1 == count
          ? n
          : std::min(n, static_cast<int>(std::int64_t{units} * (index + 1) / count) * align);
  return {begin, end};
}

int images_per_gemm(const layers::ConvShape& shape) {
  // About 256 positions keep the register tiles busy; beyond that more images only spread the
  // maps a pass reads over more memory.
  constexpr int kPositions = 256;
  return std::clamp((kPositions + shape.positions() - 1) / shape.positions(), 1, kGroup);
}

}  // namespace seegrasp::nn::detail
