#pragma once
// One AlexNet branch (torchvision `features` + adaptive pool + flatten): its layer shapes, the
// channels-last (HWC) maps both sessions run it on, and the steps they share (loading an image,
// the adaptive average). Inference runs it through branch_plan.hpp, training through
// training_branch.hpp. Internal to the nn module.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "layers.hpp"
#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/image.hpp"
#include "seegrasp/nn/parameters.hpp"

namespace seegrasp::nn::detail {

struct BranchLayout {
  explicit BranchLayout(const Architecture& architecture);  // input_size must be > 0

  layers::ConvShape conv[kConvLayers];
  layers::PoolShape pool[3];  // after conv 1, conv 2 and conv 5 (torchvision's places)
  layers::AdaptivePoolShape average;
  int feature_size = 0;
};

// Whether a max pool follows conv i (0-based), and which.
inline bool pool_after(int conv) { return conv == 0 || conv == 1 || conv == 4; }
inline int pool_index(int conv) { return conv == 0 ? 0 : conv == 1 ? 1 : 2; }

// A channels-last map inside a buffer: rows x cols pixels of `channels` floats, the first `pad`
// rows and columns (and any beyond the data) zero.
struct HwcMap {
  std::size_t offset = 0;  // in the buffer, of padded pixel (0, 0)
  int rows = 0, cols = 0, channels = 0, pad = 0;
  int row_floats() const { return cols * channels; }
  std::size_t floats() const { return std::size_t(rows) * row_floats(); }
  // Offset of data pixel (0, 0) (inside the padding).
  std::size_t origin() const {
    return offset + std::size_t(pad) * row_floats() + std::size_t(pad) * channels;
  }
};

// The image, normalised as image_to_input() does, into `map`'s data pixels (map at `buffer`).
// Throws ConfigError naming `what` if check_image() fails.
void load_image_hwc(const ImageView& image, int input_size, PixelFormat format,
                    const InputNormalization& normalization, const HwcMap& map, float* buffer,
                    std::string_view what);

// AdaptiveAvgPool2d (PyTorch's bins) of an HWC map (row stride src_row floats) into planar
// features flattened (C, H, W), channels [c_begin, c_end); each bin summed in row-major order.
void adaptive_average_hwc(const layers::AdaptivePoolShape& a, const float* src, int src_row,
                          float* features, int c_begin, int c_end);
// Its adjoint: dx (unpadded HWC, overwritten) from the features' gradient.
void adaptive_average_hwc_backward(const layers::AdaptivePoolShape& a, const float* d_features,
                                   float* dx);

// Training runs the branch on groups of up to kGroup consecutive images, one thread each; a layer
// whose maps are small runs several images as one implicit GEMM (images_per_gemm). Results
// depend on the grouping, which the caller fixes (not on the thread count).
inline constexpr int kGroup = 8;
int images_per_gemm(const layers::ConvShape& shape);

// [begin, end) of part `index` of `count` near-equal parts of [0, n), boundaries rounded to a
// multiple of `align` (the last part takes the rest).
struct Range {
  int begin, end;
};
Range split(int n, int count, int index, int align = 1);

}  // namespace seegrasp::nn::detail
