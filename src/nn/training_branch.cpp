#include "training_branch.hpp"

#include <algorithm>
#include <cstring>

namespace seegrasp::nn::detail {
namespace {

// Whether conv i's output is the next conv's padded input (conv 3 and 4: no pool between).
bool output_is_next_input(int conv) { return conv == 2 || conv == 3; }

}  // namespace

TrainingBranch::TrainingBranch(const BranchLayout& layout, const KernelTable& kernels)
    : layout_(&layout), kernels_(&kernels) {
  // A record: every conv input (padded), the outputs that feed pools, the last pool's output.
  for (int i = 0; i < kConvLayers; ++i) {
    const layers::ConvShape& s = layout.conv[i];
    conv_[i].in = HwcMap{record_floats_, s.in_height + 2 * s.padding, s.in_width + 2 * s.padding,
                         s.in_channels, s.padding};
    record_floats_ += conv_[i].in.floats();
  }
  std::size_t pre_pool = 0, largest_dx = layout.average.input_size();
  int widest = 0;
  for (int i = 0; i < kConvLayers; ++i) {
    const layers::ConvShape& s = layout.conv[i];
    Conv& c = conv_[i];
    if (output_is_next_input(i)) {
      c.out = conv_[i + 1].in;
    } else {
      c.out = HwcMap{record_floats_, s.out_height(), s.out_width(), s.out_channels, 0};
      record_floats_ += c.out.floats();
      pre_pool = std::max(pre_pool, c.out.floats());
    }
    // The input gradient of a stride-1 "same" convolution reads dy padded by kernel - 1 - padding
    // (conv 1 has none: the images need no gradient).
    const int pad = i == 0 ? 0 : s.kernel - 1 - s.padding;
    c.dy = HwcMap{0, s.out_height() + 2 * pad, s.out_width() + 2 * pad, s.out_channels, pad};
    dy_slot_ = std::max(dy_slot_, c.dy.floats());
    largest_dx = std::max(largest_dx, s.input_size());
    widest = std::max({widest, s.out_channels, s.in_channels});
    c.per_gemm = images_per_gemm(s);
    c.gradient_offset = gradient_floats_;
    gradient_floats_ += s.weight_size() + std::size_t(s.out_channels);
  }
  const layers::PoolShape& last = layout.pool[2];
  pool_out3_ = HwcMap{record_floats_, last.out_height(), last.out_width(), last.channels, 0};
  record_floats_ += pool_out3_.floats();
  for (int j = 0; j < 3; ++j) {
    pool_index_offset_[j] = record_indices_;
    record_indices_ += layout.pool[j].output_size();
  }
  // Pad slots to whole cache lines, so that images never share one.
  const auto line = [](std::size_t n) { return (n + 15) / 16 * 16; };
  dy_slot_ = line(dy_slot_);
  dx_slot_ = line(largest_dx);
  da_slot_ = line(pre_pool);
  work_floats_ = std::size_t(kGroup) * (dy_slot_ + dx_slot_ + da_slot_) + 2 * line(widest);
  zero_bias_ = FloatBuffer(line(widest));
  // The offset tables span kGroup records and work slots: now that their sizes are known. A
  // bf16 map's last depth pair may read one element past its map: slack at the end.
  bf16_map_words_ = std::size_t(kGroup) * std::max(record_floats_, dy_slot_) + 32;
  for (int i = 0; i < kConvLayers; ++i) {
    plan_tables(conv_[i], layout.conv[i]);
    plan_pairs(conv_[i], layout.conv[i]);
    dy_pair_words_ = std::max(dy_pair_words_, std::size_t(kGroup) * conv_[i].pairs_per_image *
                                                  layout.conv[i].out_channels);
  }
}

void TrainingBranch::plan_pairs(Conv& c, const layers::ConvShape& s) const {
  const int kk = s.kernel, cin = s.in_channels, cout = s.out_channels;
  // Depth pairs: per ky, the (kx, c) row of the window, two elements a pair.
  const int row_pairs = (kk * cin + 1) / 2, drow_pairs = (kk * cout + 1) / 2;
  for (int ky = 0; ky < kk; ++ky) {
    for (int t = 0; t < row_pairs; ++t) c.pair_offset.push_back(ky * c.in.row_floats() + 2 * t);
    if (c.dy.pad == 0) continue;
    for (int t = 0; t < drow_pairs; ++t) c.dpair_offset.push_back(ky * c.dy.row_floats() + 2 * t);
  }
  // Position pairs of the weight gradient: neighbours within an output row, an odd last one
  // alone.
  const int ow = s.out_width(), half = (ow + 1) / 2;
  c.pairs_per_image = s.out_height() * half;
  for (int g = 0; g < kGroup; ++g) {
    for (int oy = 0; oy < s.out_height(); ++oy) {
      for (int j = 0; j < half; ++j) {
        const std::size_t q = std::size_t(g) * s.positions() + oy * ow + 2 * j;
        c.pair_in.push_back(c.p_in[q]);
        c.pair_first.push_back(c.p_dy[q]);
        c.pair_second.push_back(2 * j + 1 < ow ? c.p_dy[q + 1] : -1);
        c.pair_dy.push_back(static_cast<std::int32_t>(
            (std::size_t(g) * c.pairs_per_image + std::size_t(oy) * half + j) * cout));
      }
    }
  }
}

void TrainingBranch::plan_tables(Conv& c, const layers::ConvShape& s) const {
  const int positions = s.positions(), kk = s.kernel;
  const int row_in = c.in.row_floats(), cin = s.in_channels, cout = s.out_channels;
  c.k_offset.resize(s.patch_size());
  for (int ky = 0; ky < kk; ++ky) {
    for (int kx = 0; kx < kk; ++kx) {
      for (int ci = 0; ci < cin; ++ci) c.k_offset[(ky * kk + kx) * cin + ci] = ky * row_in + kx * cin + ci;
    }
  }
  c.p_in.resize(std::size_t(kGroup) * positions);
  c.p_out.resize(c.p_in.size());
  c.p_dy.resize(c.p_in.size());
  for (int g = 0; g < kGroup; ++g) {
    const auto record = static_cast<std::int32_t>(g * record_floats_);
    const auto slot = static_cast<std::int32_t>(g * dy_slot_);
    for (int oy = 0; oy < s.out_height(); ++oy) {
      for (int ox = 0; ox < s.out_width(); ++ox) {
        const std::size_t q = std::size_t(g) * positions + oy * s.out_width() + ox;
        c.p_in[q] = record + oy * s.stride * row_in + ox * s.stride * cin;
        c.p_out[q] = record + oy * c.out.row_floats() + ox * cout;
        c.p_dy[q] = slot + (oy + c.dy.pad) * c.dy.row_floats() + (ox + c.dy.pad) * cout;
      }
    }
  }
  if (c.dy.pad == 0) return;  // conv 1: no input gradient
  // The input gradient as a convolution of the padded dy with the turned weights: its rows are
  // input pixels (the same grid as the outputs), its depth (ky, kx, output channel).
  const int row_dy = c.dy.row_floats();
  c.dk_offset.resize(std::size_t(kk) * kk * cout);
  for (int ky = 0; ky < kk; ++ky) {
    for (int kx = 0; kx < kk; ++kx) {
      for (int co = 0; co < cout; ++co) c.dk_offset[(ky * kk + kx) * cout + co] = ky * row_dy + kx * cout + co;
    }
  }
  const int in_positions = s.in_height * s.in_width;
  c.dp_in.resize(std::size_t(kGroup) * in_positions);
  c.dp_out.resize(c.dp_in.size());
  for (int g = 0; g < kGroup; ++g) {
    for (int y = 0; y < s.in_height; ++y) {
      for (int x = 0; x < s.in_width; ++x) {
        const std::size_t q = std::size_t(g) * in_positions + y * s.in_width + x;
        c.dp_in[q] = static_cast<std::int32_t>(g * dy_slot_) + y * row_dy + x * cout;
        c.dp_out[q] = static_cast<std::int32_t>(g * dx_slot_ + (y * s.in_width + x) * cin);
      }
    }
  }
}

void TrainingBranch::prepare(const Parameters& weights, layers::Products products) {
  const KernelTable& k = *kernels_;
  for (int i = 0; i < kConvLayers; ++i) {
    const layers::ConvShape& s = layout_->conv[i];
    Conv& c = conv_[i];
    const float* w = weights.conv_weight(i).data();
    if (products == layers::Products::Bf16) {
      pack_bf16(i, w);
      continue;
    }
    const std::size_t forward = k.conv_weights_floats(s.out_channels, s.patch_size());
    if (c.packed.size() != forward) c.packed = FloatBuffer(forward);
    k.conv_pack_weights(s.out_channels, s.in_channels, s.kernel, w, c.packed.data());
    if (c.dy.pad == 0) continue;
    turn(i, w);
    const int kk = s.kernel, cin = s.in_channels, cout = s.out_channels;
    const std::size_t turned = k.conv_weights_floats(cin, kk * kk * cout);
    if (c.packed_turned.size() != turned) c.packed_turned = FloatBuffer(turned);
    k.conv_pack_weights(cin, cout, kk, turned_.data(), c.packed_turned.data());
  }
}

// Conv i's weights turned into turned_: [in][out][kernel][kernel], each filter rotated by 180
// degrees (the input gradient's convolution).
void TrainingBranch::turn(int i, const float* w) {
  const layers::ConvShape& s = layout_->conv[i];
  const int kk = s.kernel, cin = s.in_channels, cout = s.out_channels;
  if (turned_.size() < s.weight_size()) turned_ = FloatBuffer(s.weight_size());
  for (int co = 0; co < cout; ++co) {
    for (int ci = 0; ci < cin; ++ci) {
      for (int t = 0; t < kk * kk; ++t) {
        turned_[(std::size_t(ci) * cout + co) * kk * kk + t] =
            w[(std::size_t(co) * cin + ci) * kk * kk + (kk * kk - 1 - t)];
      }
    }
  }
}

// The bf16 weights of conv i: forward, and turned for the input gradient.
void TrainingBranch::pack_bf16(int i, const float* w) {
  const KernelTable& k = *kernels_;
  const layers::ConvShape& s = layout_->conv[i];
  Conv& c = conv_[i];
  const int kk = s.kernel, cin = s.in_channels, cout = s.out_channels;
  c.packed16.resize(k.conv_bf16_weights_words(cout, cin, kk));
  k.conv_pack_weights_bf16(cout, cin, kk, w, c.packed16.data());
  if (c.dy.pad == 0) return;
  turn(i, w);
  c.packed16_turned.resize(k.conv_bf16_weights_words(cin, cout, kk));
  k.conv_pack_weights_bf16(cin, cout, kk, turned_.data(), c.packed16_turned.data());
}

void TrainingBranch::load(const ImageView& image, PixelFormat format,
                          const InputNormalization& normalization, float* record,
                          std::string_view what) const {
  load_image_hwc(image, layout_->conv[0].in_height, format, normalization, conv_[0].in, record,
                 what);
}

// Conv i on a group: bias + W x input, then ReLU, into each record's output map.
void TrainingBranch::forward_conv(int i, const Parameters& weights, float* records, int count,
                                  const Bf16Work* bf16) const {
  const KernelTable& k = *kernels_;
  const layers::ConvShape& s = layout_->conv[i];
  const Conv& c = conv_[i];
  const float* bias = weights.conv_bias(i).data();
  if (bf16 != nullptr) {
    for (int g = 0; g < count; ++g) {
      const std::size_t at = std::size_t(g) * record_floats_ + c.in.offset;
      k.to_bf16(records + at, bf16->maps + at, c.in.floats());
    }
  }
  for (int first = 0; first < count; first += c.per_gemm) {
    const int n = std::min(c.per_gemm, count - first);
    const std::size_t base = std::size_t(first) * record_floats_;
    if (bf16 != nullptr) {
      const DirectConvBf16 d{static_cast<int>(c.pair_offset.size()), n * s.positions(),
                             s.out_channels, c.pair_offset.data(), c.p_in.data(), c.p_out.data()};
      k.conv_direct_bf16(d, c.packed16.data(), bias, bf16->maps + base + c.in.offset,
                         records + base + c.out.origin(), 0, d.positions, 0, s.out_channels,
                         /*relu=*/true);
      continue;
    }
    const DirectConv d{s.patch_size(), n * s.positions(), s.out_channels, c.k_offset.data(),
                       c.p_in.data(), c.p_out.data()};
    k.conv_direct(d, c.packed.data(), bias, records + base + c.in.offset,
                  records + base + c.out.origin(), 0, d.positions, 0, s.out_channels,
                  /*relu=*/true);
  }
}

void TrainingBranch::forward(const Parameters& weights, float* records, std::int32_t* indices,
                             int count, float* const* features, const Bf16Work* bf16,
                             Profiler::Clock& clock, int first_stage) const {
  const KernelTable& k = *kernels_;
  for (int i = 0; i < kConvLayers; ++i) {
    const Conv& c = conv_[i];
    forward_conv(i, weights, records, count, bf16);
    clock.lap(first_stage + i);
    if (!pool_after(i)) continue;
    const int j = pool_index(i);
    const layers::PoolShape& ps = layout_->pool[j];
    const HwcMap& dest = j < 2 ? conv_[i + 1].in : pool_out3_;
    const PoolHwc pool{ps.channels,    ps.kernel,       ps.stride,       ps.out_height(),
                       ps.out_width(), c.out.row_floats(), dest.row_floats()};
    for (int g = 0; g < count; ++g) {
      float* record = records + std::size_t(g) * record_floats_;
      k.maxpool_hwc_argmax(pool, ps.in_width, record + c.out.origin(), record + dest.origin(),
                           indices + g * record_indices_ + pool_index_offset_[j]);
      if (j == 2) {
        adaptive_average_hwc(layout_->average, record + dest.origin(), dest.row_floats(),
                             features[g], 0, ps.channels);
      }
    }
    clock.lap(first_stage + kConvLayers);
  }
}

// dA (conv `conv`'s output gradient, unpadded, overwritten) from its pool's output gradient.
void TrainingBranch::pool_backward(int conv, const float* record, const std::int32_t* index,
                                   const float* dpool, float* da) const {
  (void)record;
  const layers::PoolShape& ps = layout_->pool[pool_index(conv)];
  const int channels = ps.channels;
  std::memset(da, 0, sizeof(float) * ps.input_size());
  const std::int32_t* arg = index + pool_index_offset_[pool_index(conv)];
  const std::size_t outputs = std::size_t(ps.out_height()) * ps.out_width();
  for (std::size_t o = 0; o < outputs; ++o) {
    for (int ch = 0; ch < channels; ++ch) {
      const std::size_t at = o * channels + ch;
      da[std::size_t(arg[at]) * channels + ch] += dpool[at];
    }
  }
}

// dy (padded map, written whole: zero ring) = grad * (conv output > 0); grad unpadded HWC.
void TrainingBranch::mask_into_dy(int conv, const float* record, const float* grad,
                                  float* dy) const {
  const Conv& c = conv_[conv];
  const layers::ConvShape& s = layout_->conv[conv];
  const int cout = s.out_channels, pad = c.dy.pad, ow = s.out_width(), oh = s.out_height();
  const float* act = record + c.out.origin();
  const std::size_t row = std::size_t(c.dy.row_floats());
  std::memset(dy, 0, sizeof(float) * row * pad);  // top ring
  for (int y = 0; y < oh; ++y) {
    float* out = dy + (std::size_t(y) + pad) * row;
    std::memset(out, 0, sizeof(float) * pad * cout);
    float* o = out + std::size_t(pad) * cout;
    kernels_->relu_mask(act + std::size_t(y) * c.out.row_floats(), grad + std::size_t(y) * ow * cout,
                        o, ow * cout);
    std::memset(o + std::size_t(ow) * cout, 0, sizeof(float) * pad * cout);
  }
  std::memset(dy + (std::size_t(oh) + pad) * row, 0, sizeof(float) * row * pad);  // bottom ring
}

void TrainingBranch::weight_gradient(int conv, const float* records, int count, const float* dy,
                                     float* gradients, double* bias_sums,
                                     const Bf16Work* bf16) const {
  const KernelTable& k = *kernels_;
  const layers::ConvShape& s = layout_->conv[conv];
  const Conv& c = conv_[conv];
  const int cout = s.out_channels, positions = s.positions();
  float* dw = gradients + c.gradient_offset;
  if (bf16 != nullptr) {
    // The inputs' pair maps (each value beside its right-hand neighbour's window value) and the
    // output gradient interleaved by neighbouring positions.
    const std::ptrdiff_t partner = std::ptrdiff_t(s.stride) * s.in_channels;
    for (int g = 0; g < count; ++g) {
      const std::size_t at = std::size_t(g) * record_floats_ + c.in.offset;
      k.pair_bf16(records + at, c.in.floats(), partner, bf16->pairs + at);
    }
    const int pairs = count * c.pairs_per_image;
    for (int j = 0; j < pairs; ++j) {
      k.interleave_bf16(dy + c.pair_first[j],
                        c.pair_second[j] >= 0 ? dy + c.pair_second[j] : nullptr, cout,
                        bf16->dy_pairs + c.pair_dy[j]);
    }
    const WeightGradientBf16 d{s.patch_size(), pairs, cout, c.k_offset.data(), c.pair_in.data(),
                               c.pair_dy.data()};
    k.conv_weight_gradient_bf16(d, bf16->pairs + c.in.offset, bf16->dy_pairs, dw, cout, 0,
                                s.patch_size());
  } else {
    const WeightGradient d{s.patch_size(), count * positions, cout, c.k_offset.data(),
                           c.p_in.data(), c.p_dy.data()};
    k.conv_weight_gradient(d, records + c.in.offset, dy, dw, cout, 0, s.patch_size());
  }
  // Bias: per channel, in position order, in double.
  std::fill(bias_sums, bias_sums + cout, 0.0);
  for (int q = 0; q < count * positions; ++q) {
    const float* row = dy + c.p_dy[q];
    for (int co = 0; co < cout; ++co) bias_sums[co] += row[co];
  }
  float* db = dw + s.weight_size();
  for (int co = 0; co < cout; ++co) db[co] += static_cast<float>(bias_sums[co]);
}

void TrainingBranch::input_gradient(int conv, int count, const float* dy, float* dx,
                                    const Bf16Work* bf16) const {
  const KernelTable& k = *kernels_;
  const layers::ConvShape& s = layout_->conv[conv];
  const Conv& c = conv_[conv];
  const int in_positions = s.in_height * s.in_width;
  if (bf16 != nullptr) {
    for (int g = 0; g < count; ++g) {
      k.to_bf16(dy + std::size_t(g) * dy_slot_, bf16->maps + std::size_t(g) * dy_slot_,
                c.dy.floats());
    }
  }
  for (int first = 0; first < count; first += c.per_gemm) {
    const int n = std::min(c.per_gemm, count - first);
    float* out = dx + std::size_t(first) * dx_slot_;
    if (bf16 != nullptr) {
      const DirectConvBf16 d{static_cast<int>(c.dpair_offset.size()), n * in_positions,
                             s.in_channels, c.dpair_offset.data(), c.dp_in.data(),
                             c.dp_out.data()};
      k.conv_direct_bf16(d, c.packed16_turned.data(), zero_bias_.data(),
                         bf16->maps + std::size_t(first) * dy_slot_, out, 0, d.positions, 0,
                         s.in_channels, /*relu=*/false);
      continue;
    }
    const DirectConv d{s.kernel * s.kernel * s.out_channels, n * in_positions, s.in_channels,
                       c.dk_offset.data(), c.dp_in.data(), c.dp_out.data()};
    k.conv_direct(d, c.packed_turned.data(), zero_bias_.data(), dy + std::size_t(first) * dy_slot_,
                  out, 0, d.positions, 0, s.in_channels, /*relu=*/false);
  }
}

void TrainingBranch::backward(const float* records, const std::int32_t* indices, int count,
                              const float* const* d_features, float* work, float* gradients,
                              const Bf16Work* bf16, Profiler::Clock& clock,
                              int first_stage) const {
  float* dy = work;
  float* dx = dy + std::size_t(kGroup) * dy_slot_;
  float* da = dx + std::size_t(kGroup) * dx_slot_;
  auto* bias_sums = reinterpret_cast<double*>(da + std::size_t(kGroup) * da_slot_);
  const auto record = [&](int g) { return records + std::size_t(g) * record_floats_; };
  for (int g = 0; g < count; ++g) {
    adaptive_average_hwc_backward(layout_->average, d_features[g], dx + g * dx_slot_);
  }
  for (int i = kConvLayers - 1; i >= 0; --i) {
    // dx holds the gradient at conv i's output, or at its pool's output.
    for (int g = 0; g < count; ++g) {
      const float* grad = dx + g * dx_slot_;
      if (pool_after(i)) {
        pool_backward(i, record(g), indices + g * record_indices_, grad, da + g * da_slot_);
        grad = da + g * da_slot_;
      }
      mask_into_dy(i, record(g), grad, dy + g * dy_slot_);
    }
    clock.lap(first_stage + 2 * kConvLayers);
    weight_gradient(i, records, count, dy, gradients, bias_sums, bf16);
    clock.lap(first_stage + 2 * i);
    if (i == 0) break;  // the images need no gradient
    input_gradient(i, count, dy, dx, bf16);
    clock.lap(first_stage + 2 * i + 1);
  }
}

void TrainingBranch::add_lane_sums(const float* const* lanes, int lane_count, int conv,
                                   int o_begin, int o_end, float* weight_gradient,
                                   float* bias_gradient) const {
  const layers::ConvShape& s = layout_->conv[conv];
  const Conv& c = conv_[conv];
  const int cin = s.in_channels, kk = s.kernel, cout = s.out_channels;
  const std::size_t depth = s.patch_size();
  for (int co = o_begin; co < o_end; ++co) {
    for (int ci = 0; ci < cin; ++ci) {
      for (int t = 0; t < kk * kk; ++t) {
        // Lane order [k = (ky, kx, ci)][co]; PyTorch's [co][ci][ky][kx].
        const std::size_t at = c.gradient_offset + (std::size_t(t) * cin + ci) * cout + co;
        float sum = lanes[0][at];
        for (int l = 1; l < lane_count; ++l) sum += lanes[l][at];
        weight_gradient[(std::size_t(co) * cin + ci) * kk * kk + t] += sum;
      }
    }
    const std::size_t at = c.gradient_offset + depth * cout + co;
    float sum = lanes[0][at];
    for (int l = 1; l < lane_count; ++l) sum += lanes[l][at];
    bias_gradient[co] += sum;
  }
}

}  // namespace seegrasp::nn::detail
