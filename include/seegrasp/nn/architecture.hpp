#pragma once
// The Siamese AlexNet's shape (paper §4.3, Fig. 4), as a plain configuration struct.
//
//   branch  = torchvision AlexNet `features`, channels scaled by width_multiplier:
//             conv c1@11x11 s4 p2, ReLU, maxpool 3 s2,
//             conv c2@5x5 p2, ReLU, maxpool 3 s2,
//             conv c3@3x3 p1, ReLU, conv c4@3x3 p1, ReLU, conv c5@3x3 p1, ReLU, maxpool 3 s2,
//             then AdaptiveAvgPool2d(6x6) and flatten in (C, H, W) order -> c5*36 features.
//   network = the same branch (same weights) on the current and the target image, features
//             concatenated as [current, target], then head_hidden.size() + 1 fully connected
//             layers (ReLU between them, none after the last) -> 4 raw outputs
//             [vx, vy, vz, width] (normalised labels, see LabelNormalization), and a fifth,
//             the yaw rate about the optical axis, in a model trained to turn the hand.
//
// Max-pooling uses PyTorch's floor mode; the adaptive pool uses PyTorch's bins (start =
// floor(i*in/6), end = ceil((i+1)*in/6)), so maps smaller than 6x6 are upsampled exactly as
// PyTorch does.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace seegrasp::nn {

// Channel layout of the input image. Images are always given in RGB order (or gray).
enum class PixelFormat { Gray, Rgb };

std::string_view pixel_format_name(PixelFormat format);  // "gray" | "rgb"
// Throws ConfigError naming `where` for anything but "gray" or "rgb".
PixelFormat parse_pixel_format(std::string_view name, std::string_view where);
inline int channel_count(PixelFormat format) { return format == PixelFormat::Gray ? 1 : 3; }

// AlexNet's branch channels before scaling.
inline constexpr std::array<int, 5> kAlexNetChannels = {64, 192, 384, 256, 256};
// The network always ends in [vx, vy, vz, width] ...
inline constexpr int kOutputs = 4;
// ... and, with Architecture::yaw_output, the yaw rate after them (index 4).
inline constexpr int kYawOutput = 4;
// The adaptive pool's output side (6x6).
inline constexpr int kPooledSide = 6;
// The smallest square input the branch accepts: every max-pool needs a 3x3 window.
inline constexpr int kMinInputSize = 63;
inline constexpr int kMaxInputSize = 1024;

struct Architecture {
  // Side of the square input image, pixels. 0 means "not recorded" (a model file written by
  // PyTorch without metadata); a session then needs the size from elsewhere.
  int input_size = 224;
  PixelFormat pixel_format = PixelFormat::Rgb;
  // Scales AlexNet's 64/192/384/256/256 branch channels: channel i = max(1, round(base_i * m)).
  double width_multiplier = 1.0;
  // Widths of the hidden fully connected layers; the output layer (4) follows them. The paper's
  // head is 18432 -> 4096 -> 4096 -> 1024 -> 256 -> 64 -> 4 (6 layers).
  std::vector<int> head_hidden = {4096, 4096, 1024, 256, 64};
  // Dropout probability in training, applied after each hidden layer's ReLU (never to the
  // concatenated branch features, so the target's share of the first layer stays exact and
  // cacheable). Inference never drops.
  double dropout = 0.0;
  // A fifth output, the yaw rate about the optical axis (LabelNormalization::yaw_rate_limit maps
  // it to rad/s). Off in every model before orientation: such a model turns nothing.
  bool yaw_output = false;

  // The paper's network: 224x224 RGB, full width, the paper's head, no dropout.
  static Architecture paper();
  // A fast preset that trains to a usable policy in minutes on 2 cores: 96x96 gray, width x0.25,
  // head 512-256-128-64-32.
  static Architecture quick();
  // "paper" | "quick"; throws ConfigError naming the allowed names.
  static Architecture preset(std::string_view name);

  // Throws ConfigError naming the field: input_size 0 or in [63, 1024], width_multiplier in
  // (0, 4], 0..16 hidden layers each in [1, 65536], dropout in [0, 1).
  void validate() const;

  int input_channels() const { return channel_count(pixel_format); }
  // The network's outputs: 4, or 5 with the yaw rate.
  int outputs() const { return yaw_output ? kOutputs + 1 : kOutputs; }
  std::array<int, 5> branch_channels() const;
  // Features per image after the adaptive pool: c5 * 6 * 6.
  int feature_size() const;
  // Fully connected layer count (head_hidden.size() + 1).
  int head_layers() const { return static_cast<int>(head_hidden.size()) + 1; }
  // Input and output width of head layer i: in(0) = 2 * feature_size(), out(last) = outputs().
  int head_in(int layer) const;
  int head_out(int layer) const;
  // Total trainable parameters (weights and biases).
  std::int64_t parameter_count() const;

  bool operator==(const Architecture&) const = default;
};

// Spatial side after each stage of the branch for a square input of `input_size` pixels; all
// sides are >= 1 when input_size >= kMinInputSize.
struct BranchSides {
  int conv1 = 0, pool1 = 0, pool2 = 0, pool3 = 0;  // conv2 == pool1, conv3..5 == pool2
};
BranchSides branch_sides(int input_size);

}  // namespace seegrasp::nn
