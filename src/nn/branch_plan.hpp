#pragma once
// How the inference sessions run one branch on one image: channels-last (HWC) maps in one arena,
// each layer reading a zero-padded map and writing into the next layer's; per convolution the
// method (direct: an implicit GEMM of the packed weights and the padded input, no unfolded copy;
// or Winograd) and its weights prepared once at construction. Internal to the nn module.
//
// The training session runs its own channels-last path (training_branch.hpp): it keeps every
// activation and the pools' argmax for the backward pass; inference needs only the features.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "branch.hpp"
#include "kernel_table.hpp"
#include "profiler.hpp"
#include "seegrasp/nn/image.hpp"
#include "seegrasp/nn/tensor.hpp"
#include "winograd.hpp"

namespace seegrasp::nn::detail {

enum class ConvMethod { Direct, Winograd };

struct ConvPlan {
  ConvMethod method = ConvMethod::Direct;
  layers::ConvShape shape;
  HwcMap input;        // padded
  HwcMap output;       // the next layer's input or a pool's (unpadded) input
  // Direct.
  std::vector<std::int32_t> k_offset, p_in, p_out;
  FloatBuffer packed;  // W^T for conv_direct
  // Winograd.
  WinogradMatrices matrices;
  WinogradGeometry geometry;
  FloatBuffer u;  // transformed weights
  std::size_t v_floats = 0, m_floats = 0;

  DirectConv direct() const {
    return {shape.patch_size(), shape.positions(), shape.out_channels, k_offset.data(),
            p_in.data(), p_out.data()};
  }
};

struct BranchPlanOptions {
  bool winograd = true;  // where it saves arithmetic; false: every convolution direct
};

class BranchPlan {
 public:
  BranchPlan(const BranchLayout& layout, const Parameters& weights, const KernelTable& kernels,
             const BranchPlanOptions& options);

  // Floats of the activation arena (zeroed once by the caller and then only written by
  // forward(): the padding must stay zero) and of the team's shared workspace.
  std::size_t arena_floats() const { return arena_floats_; }
  std::size_t shared_floats() const { return shared_floats_; }
  const ConvPlan& conv(int i) const { return conv_[i]; }

  // The image, normalised, into the arena (conv 1's padded input). Throws ConfigError naming
  // `what` if check_image() fails.
  void load(const ImageView& image, PixelFormat format, const InputNormalization& normalization,
            float* arena, std::string_view what) const;

  // The branch on the loaded image, cut across the threads of the enclosing OpenMP parallel
  // region (each calls it with its id and the team size); synchronises with barriers and ends
  // after one. With threads == 1 it needs no parallel region. Writes features (feature_size
  // floats, flattened C, H, W). `clock` laps the stages of stage_names().
  void forward(float* arena, float* shared, float* features, int thread, int threads,
               Profiler::Clock& clock) const;
  // "conv1 input", "conv1 multiply", "conv1 output", "conv1 wait", ..., "pool3 wait".
  static std::vector<std::string> stage_names();

 private:
  const BranchLayout* layout_;
  const Parameters* weights_;
  const KernelTable* kernels_;
  ConvPlan conv_[kConvLayers];
  HwcMap pool_out3_;  // the last max pool's output, before the adaptive average
  int input_size_ = 0;
  std::size_t arena_floats_ = 0, shared_floats_ = 0;
};

}  // namespace seegrasp::nn::detail
