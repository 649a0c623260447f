#pragma once
// One AlexNet branch (torchvision `features` + adaptive pool + flatten) as a sequence of planar
// (CHW) layer kernels over buffers owned by the training session, which keeps every activation
// and argmax for the backward pass (inference runs branch_plan.hpp instead). Internal to the nn
// module.
#include <cstddef>
#include <cstdint>
#include <span>

#include "seegrasp/nn/architecture.hpp"
#include "layers.hpp"
#include "seegrasp/nn/parameters.hpp"
#include "profiler.hpp"

namespace seegrasp::nn::detail {

struct BranchLayout {
  explicit BranchLayout(const Architecture& architecture);  // input_size must be > 0

  layers::ConvShape conv[kConvLayers];
  layers::PoolShape pool[3];
  layers::AdaptivePoolShape average;
  std::size_t input_floats = 0;
  std::size_t record_floats = 0;   // input + every activation kept for backward
  std::size_t record_indices = 0;  // max-pool argmax entries
  std::size_t max_activation = 0;  // largest single activation, for gradient buffers
  int feature_size = 0;
};

// Where one image's activations live. conv[i] holds the ReLU's output (in place), pool[i] the
// max-pool's, features the adaptive pool's (flattened C, H, W).
struct BranchRecord {
  float* input = nullptr;
  float* conv[kConvLayers] = {};
  float* pool[3] = {};
  std::int32_t* argmax[3] = {};
  float* features = nullptr;

  // Carves the record out of `floats` (record_floats) and `indices` (record_indices; nullptr:
  // no argmax, for inference); features are stored separately (feature_size floats), usually a
  // row of the head's input matrix.
  void bind(const BranchLayout& layout, float* floats, std::int32_t* indices, float* features);
};

struct BranchGradients {
  float* weight[kConvLayers] = {};
  float* bias[kConvLayers] = {};
};

// Training runs the branch on groups of up to kGroup images, layer by layer: a layer whose maps
// are small multiplies several images in one GEMM (images_per_gemm), which amortises packing its
// weights. Results depend on the grouping, which the caller fixes (not on the thread count).
inline constexpr int kGroup = 8;
int images_per_gemm(const layers::ConvShape& shape);

// Forward of records.size() <= kGroup images, one thread. `clock` laps stage first_stage + i
// after conv i and first_stage + kConvLayers after the pools (training_session.cpp's stages).
void branch_forward_images(const BranchLayout& layout, const Parameters& weights,
                           std::span<const BranchRecord> records, layers::Scratch& scratch,
                           Profiler::Clock& clock, int first_stage);
// Backward of the same group; d_features[g] is image g's feature gradient. work_a and work_b
// hold records.size() * max_activation floats each. Laps like the forward pass.
void branch_backward_images(const BranchLayout& layout, const Parameters& weights,
                            std::span<const BranchRecord> records,
                            std::span<const float* const> d_features,
                            const BranchGradients& gradients, float* work_a, float* work_b,
                            layers::Scratch& scratch, Profiler::Clock& clock, int first_stage);

// [begin, end) of part `index` of `count` near-equal parts of [0, n), boundaries rounded to a
// multiple of `align` (the last part takes the rest).
struct Range {
  int begin, end;
};
Range split(int n, int count, int index, int align = 1);

}  // namespace seegrasp::nn::detail
