#include "branch.hpp"

#include <algorithm>

namespace seegrasp::nn::detail {

BranchLayout::BranchLayout(const Architecture& a) {
  static constexpr int kKernel[kConvLayers] = {11, 5, 3, 3, 3};
  static constexpr int kStride[kConvLayers] = {4, 1, 1, 1, 1};
  static constexpr int kPadding[kConvLayers] = {2, 2, 1, 1, 1};
  const auto channels = a.branch_channels();
  int c = a.input_channels(), side = a.input_size;
  input_floats = std::size_t(c) * side * side;
  record_floats = input_floats;
  std::size_t largest = input_floats;
  int pool_index = 0;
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
    record_floats += conv[i].output_size();
    largest = std::max(largest, conv[i].output_size());
    // torchvision places a max-pool after conv 1, conv 2 and conv 5.
    if (i == 0 || i == 1 || i == 4) {
      pool[pool_index] = layers::PoolShape{.channels = c, .in_height = side, .in_width = side};
      side = pool[pool_index].out_height();
      record_floats += pool[pool_index].output_size();
      record_indices += pool[pool_index].output_size();
      ++pool_index;
    }
  }
  average = layers::AdaptivePoolShape{.channels = c, .in_height = side, .in_width = side};
  feature_size = static_cast<int>(average.output_size());
  max_activation = largest;
}

void BranchRecord::bind(const BranchLayout& layout, float* floats, std::int32_t* indices,
                        float* feature_row) {
  input = floats;
  floats += layout.input_floats;
  int pool_index = 0;
  for (int i = 0; i < kConvLayers; ++i) {
    conv[i] = floats;
    floats += layout.conv[i].output_size();
    if (i == 0 || i == 1 || i == 4) {
      pool[pool_index] = floats;
      argmax[pool_index] = indices;
      floats += layout.pool[pool_index].output_size();
      if (indices != nullptr) indices += layout.pool[pool_index].output_size();
      ++pool_index;
    }
  }
  features = feature_row;
}

namespace {

// Input of conv i: the image, a pool's output or the previous ReLU's.
const float* conv_input(const BranchRecord& r, int i) {
  switch (i) {
    case 0:
      return r.input;
    case 1:
      return r.pool[0];
    case 2:
      return r.pool[1];
    default:
      return r.conv[i - 1];
  }
}

const float* weight(const Parameters& p, int i) { return p.conv_weight(i).data(); }
const float* bias(const Parameters& p, int i) { return p.conv_bias(i).data(); }

}  // namespace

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
  // About 256 GEMM columns keep the micro-kernel busy; beyond that grouping only costs memory.
  constexpr int kColumns = 256;
  return std::clamp((kColumns + shape.positions() - 1) / shape.positions(), 1, kGroup);
}

namespace {

// Runs `f(first, count)` over consecutive sub-groups of `images` images of size `per`.
template <typename F>
void in_groups(int images, int per, F&& f) {
  for (int first = 0; first < images; first += per) f(first, std::min(per, images - first));
}

}  // namespace

void branch_forward_images(const BranchLayout& l, const Parameters& w,
                           std::span<const BranchRecord> records, layers::Scratch& scratch,
                           Profiler::Clock& clock, int first_stage) {
  const int n = static_cast<int>(records.size());
  const float* x[kGroup];
  float* y[kGroup];
  int pool_index = 0;
  for (int i = 0; i < kConvLayers; ++i) {
    for (int g = 0; g < n; ++g) {
      x[g] = conv_input(records[g], i);
      y[g] = records[g].conv[i];
    }
    in_groups(n, images_per_gemm(l.conv[i]), [&](int first, int count) {
      layers::conv2d_forward_images(l.conv[i], count, x + first, weight(w, i), bias(w, i),
                                    y + first, scratch, /*relu=*/true);
    });
    clock.lap(first_stage + i);
    if (i == 0 || i == 1 || i == 4) {
      for (const auto& r : records) {
        layers::maxpool_forward(l.pool[pool_index], r.conv[i], r.pool[pool_index],
                                r.argmax[pool_index]);
      }
      ++pool_index;
    }
    clock.lap(first_stage + kConvLayers);
  }
  for (const auto& r : records) layers::adaptive_avgpool_forward(l.average, r.pool[2], r.features);
  clock.lap(first_stage + kConvLayers);
}

void branch_backward_images(const BranchLayout& l, const Parameters& w,
                            std::span<const BranchRecord> records,
                            std::span<const float* const> d_features, const BranchGradients& gr,
                            float* work_a, float* work_b, layers::Scratch& scratch,
                            Profiler::Clock& clock, int first_stage) {
  const int n = static_cast<int>(records.size());
  float* a[kGroup];
  float* b[kGroup];
  const float* x[kGroup];
  for (int g = 0; g < n; ++g) {
    a[g] = work_a + l.max_activation * g;
    b[g] = work_b + l.max_activation * g;
  }
  const auto relu_mask = [&](int conv, float* const* grads) {
    for (int g = 0; g < n; ++g) {
      layers::relu_backward({records[g].conv[conv], l.conv[conv].output_size()},
                            {grads[g], l.conv[conv].output_size()});
    }
  };
  // conv i's backward for the group: dy in dy[], input gradients (if any) into dx[].
  const auto conv_backward = [&](int i, float* const* dy, float* const* dx) {
    clock.lap(first_stage + kConvLayers);  // the pools and ReLU masks before it
    for (int g = 0; g < n; ++g) x[g] = conv_input(records[g], i);
    in_groups(n, images_per_gemm(l.conv[i]), [&](int first, int count) {
      layers::conv2d_backward_images(l.conv[i], count, x + first, weight(w, i), dy + first,
                                     gr.weight[i], gr.bias[i], dx ? dx + first : nullptr, scratch);
    });
    clock.lap(first_stage + i);
  };
  for (int g = 0; g < n; ++g) {
    layers::adaptive_avgpool_backward(l.average, d_features[g], a[g]);
    layers::maxpool_backward(l.pool[2], a[g], records[g].argmax[2], b[g]);
  }
  relu_mask(4, b);
  conv_backward(4, b, a);
  relu_mask(3, a);
  conv_backward(3, a, b);
  relu_mask(2, b);
  conv_backward(2, b, a);  // a: d pool2 output
  for (int g = 0; g < n; ++g) layers::maxpool_backward(l.pool[1], a[g], records[g].argmax[1], b[g]);
  relu_mask(1, b);
  conv_backward(1, b, a);  // a: d pool1 output
  for (int g = 0; g < n; ++g) layers::maxpool_backward(l.pool[0], a[g], records[g].argmax[0], b[g]);
  relu_mask(0, b);
  conv_backward(0, b, nullptr);  // the images need no gradient
}

}  // namespace seegrasp::nn::detail
