#include "seegrasp/nn/architecture.hpp"

#include <cmath>
#include <string>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::nn {

std::string_view pixel_format_name(PixelFormat format) {
  return format == PixelFormat::Gray ? "gray" : "rgb";
}

PixelFormat parse_pixel_format(std::string_view name, std::string_view where) {
  if (name == "gray") return PixelFormat::Gray;
  if (name == "rgb") return PixelFormat::Rgb;
  throw ConfigError(std::string(where) + " = \"" + std::string(name) +
                    "\": expected \"gray\" or \"rgb\"");
}

Architecture Architecture::paper() { return Architecture{}; }

Architecture Architecture::quick() {
  return Architecture{.input_size = 96,
                      .pixel_format = PixelFormat::Gray,
                      .width_multiplier = 0.25,
                      .head_hidden = {512, 256, 128, 64, 32},
                      .dropout = 0.0};
}

Architecture Architecture::preset(std::string_view name) {
  if (name == "paper") return paper();
  if (name == "quick") return quick();
  throw ConfigError("architecture preset \"" + std::string(name) +
                    "\": expected \"paper\" or \"quick\"");
}

void Architecture::validate() const {
  constexpr std::string_view where = "architecture";
  if (input_size != 0 && (input_size < kMinInputSize || input_size > kMaxInputSize)) {
    check::fail(where, "input_size", input_size,
                "0 (not recorded) or a side in [63, 1024] pixels (every max-pool needs a 3x3 "
                "window)");
  }
  if (pixel_format != PixelFormat::Gray && pixel_format != PixelFormat::Rgb) {
    check::fail(where, "pixel_format", static_cast<int>(pixel_format), "gray or rgb");
  }
  check::in_range(where, "width_multiplier", width_multiplier, 1e-6, 4.0);
  if (head_hidden.size() > 16) {
    check::fail(where, "head_hidden.size()", head_hidden.size(), "at most 16 hidden layers");
  }
  for (std::size_t i = 0; i < head_hidden.size(); ++i) {
    if (head_hidden[i] < 1 || head_hidden[i] > 65536) {
      check::fail(where, "head_hidden[" + std::to_string(i) + "]", head_hidden[i],
                  "a width in [1, 65536]");
    }
  }
  if (!(std::isfinite(dropout) && dropout >= 0.0 && dropout < 1.0)) {
    check::fail(where, "dropout", dropout, "a probability in [0, 1)");
  }
}

std::array<int, 5> Architecture::branch_channels() const {
  std::array<int, 5> channels{};
  for (int i = 0; i < 5; ++i) {
    const long scaled = std::lround(kAlexNetChannels[i] * width_multiplier);
    channels[i] = scaled < 1 ? 1 : static_cast<int>(scaled);
  }
  return channels;
}

int Architecture::feature_size() const { return branch_channels()[4] * kPooledSide * kPooledSide; }

int Architecture::head_in(int layer) const {
  return layer == 0 ? 2 * feature_size() : head_hidden[layer - 1];
}

int Architecture::head_out(int layer) const {
  return layer == static_cast<int>(head_hidden.size()) ? outputs() : head_hidden[layer];
}

std::int64_t Architecture::parameter_count() const {
  const auto channels = branch_channels();
  static constexpr int kKernels[5] = {11, 5, 3, 3, 3};
  std::int64_t count = 0;
  int in = input_channels();
  for (int i = 0; i < 5; ++i) {
    count += std::int64_t{channels[i]} * in * kKernels[i] * kKernels[i] + channels[i];
    in = channels[i];
  }
  for (int l = 0; l < head_layers(); ++l) {
    count += std::int64_t{head_out(l)} * head_in(l) + head_out(l);
  }
  return count;
}

BranchSides branch_sides(int input_size) {
  BranchSides sides;
  sides.conv1 = (input_size + 2 * 2 - 11) / 4 + 1;
  sides.pool1 = (sides.conv1 - 3) / 2 + 1;
  sides.pool2 = (sides.pool1 - 3) / 2 + 1;
  sides.pool3 = (sides.pool2 - 3) / 2 + 1;
  return sides;
}

}  // namespace seegrasp::nn
