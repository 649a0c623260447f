#pragma once
// The AlexNet branch as training runs it, channels last (HWC). Each image keeps a record: every
// convolution's input as a zero-padded map (the image, the pools' outputs, conv 3's and 4's
// outputs), conv 1's, 2's and 5's outputs before their pools, and the pools' argmax. The
// convolutions are implicit GEMMs over those maps (kernel_table.hpp), so nothing is unfolded or
// packed per image: conv_direct for the forward pass (bias and ReLU fused) and, with the weights
// turned (transposed and flipped), for the input gradients over a zero-padded output gradient;
// conv_weight_gradient for the weight gradients, summed over a group's positions. With bf16
// products (layers::Products::Bf16) the same GEMMs run on bf16 copies of their operands
// (conv_avx512_bf16.cpp): the maps are converted per group into the thread's Bf16Work, the
// weights when prepared; everything else stays float32. Internal to the nn module.
//
// Threading: forward() and backward() run one group of images on the calling thread and may run
// concurrently on disjoint records and workspaces; prepare() must not run meanwhile.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "branch.hpp"
#include "kernel_table.hpp"
#include "profiler.hpp"
#include "seegrasp/nn/parameters.hpp"
#include "seegrasp/nn/tensor.hpp"

namespace seegrasp::nn::detail {

// A thread's buffers for bf16 products (Bf16Sizes), null for float32.
struct Bf16Work {
  std::uint16_t* maps = nullptr;     // bf16 copies of a group's maps
  std::uint32_t* pairs = nullptr;    // pair maps of a group's conv inputs
  std::uint32_t* dy_pairs = nullptr;  // a group's interleaved output gradients
};

class TrainingBranch {
 public:
  TrainingBranch(const BranchLayout& layout, const KernelTable& kernels);

  // One image's record (floats, and argmax entries), one thread's backward workspace for a
  // group, one lane's weight gradients (per conv: dW^T [depth][out_channels], then the bias).
  std::size_t record_floats() const { return record_floats_; }
  std::size_t record_indices() const { return record_indices_; }
  std::size_t work_floats() const { return work_floats_; }
  std::size_t gradient_floats() const { return gradient_floats_; }
  // Words of each Bf16Work buffer (maps in uint16, pairs and dy_pairs in uint32).
  std::size_t bf16_map_words() const { return bf16_map_words_; }
  std::size_t pair_words() const { return std::size_t(kGroup) * record_floats_; }
  std::size_t dy_pair_words() const { return dy_pair_words_; }
  const BranchLayout& layout() const { return *layout_; }

  // Packs the weights for the convolutions (forward, and turned for the input gradients; in
  // bf16 too with Products::Bf16): call whenever they changed, before forward() or backward().
  // Allocates only on the first call.
  void prepare(const Parameters& weights, layers::Products products);

  // The image into a record's conv 1 input. Throws ConfigError naming `what` (check_image()).
  void load(const ImageView& image, PixelFormat format, const InputNormalization& normalization,
            float* record, std::string_view what) const;

  // Forward of `count` <= kGroup consecutive records (record g at records + g * record_floats(),
  // its argmax at indices + g * record_indices()), features[g] its flattened (C, H, W) features.
  // Laps conv i at first_stage + i and the pools at first_stage + kConvLayers.
  // `bf16`: the thread's buffers, for bf16 products (then prepare()d with them); null: float32.
  void forward(const Parameters& weights, float* records, std::int32_t* indices, int count,
               float* const* features, const Bf16Work* bf16, Profiler::Clock& clock,
               int first_stage) const;

  // Backward of the same records from their feature gradients: adds every conv's weight and
  // bias gradient to `gradients` (gradient_floats(), the lane layout). `work`: work_floats().
  // Laps conv i's weight gradient at first_stage + 2 i, its input gradient at
  // first_stage + 2 i + 1, the pools and ReLU masks at first_stage + 2 kConvLayers.
  void backward(const float* records, const std::int32_t* indices, int count,
                const float* const* d_features, float* work, float* gradients,
                const Bf16Work* bf16, Profiler::Clock& clock, int first_stage) const;

  // Adds the sum over `lanes` (in order) of conv i's lane gradients to the caller's tensors in
  // PyTorch's layout, output channels [o_begin, o_end).
  void add_lane_sums(const float* const* lanes, int lane_count, int conv, int o_begin, int o_end,
                     float* weight_gradient, float* bias_gradient) const;

 private:
  struct Conv {
    HwcMap in, out;  // in a record: the padded input, the output (maybe the next input)
    HwcMap dy;       // in a work slot: the output gradient, padded for the input gradient
    int per_gemm = 1;
    std::vector<std::int32_t> k_offset, p_in, p_out, p_dy;  // kGroup images side by side
    std::vector<std::int32_t> dk_offset, dp_in, dp_out;     // the input gradient's
    FloatBuffer packed, packed_turned;
    // bf16: depth pairs (forward, input gradient), position pairs of the weight gradient (the
    // pair map offset, the interleaved dy's word offset, the two dy rows, -1: none), weights.
    std::vector<std::int32_t> pair_offset, dpair_offset;
    std::vector<std::int32_t> pair_in, pair_dy, pair_first, pair_second;
    int pairs_per_image = 0;
    std::vector<std::uint32_t> packed16, packed16_turned;
    std::size_t gradient_offset = 0;  // dW^T then bias, in a lane's gradients
  };
  void plan_tables(Conv& c, const layers::ConvShape& s) const;
  void plan_pairs(Conv& c, const layers::ConvShape& s) const;
  void pack_bf16(int conv, const float* weight);
  void turn(int conv, const float* weight);
  void forward_conv(int conv, const Parameters& weights, float* records, int count,
                    const Bf16Work* bf16) const;
  void pool_backward(int conv, const float* record, const std::int32_t* index, const float* dpool,
                     float* da) const;
  void mask_into_dy(int conv, const float* record, const float* grad, float* dy) const;
  void weight_gradient(int conv, const float* records, int count, const float* dy,
                       float* gradients, double* bias_sums, const Bf16Work* bf16) const;
  void input_gradient(int conv, int count, const float* dy, float* dx,
                      const Bf16Work* bf16) const;

  const BranchLayout* layout_;
  const KernelTable* kernels_;
  Conv conv_[kConvLayers];
  HwcMap pool_out3_;                       // in a record: the last pool's output
  std::size_t pool_index_offset_[3] = {};  // in a record's argmax entries
  std::size_t record_floats_ = 0, record_indices_ = 0, gradient_floats_ = 0, work_floats_ = 0;
  std::size_t dy_slot_ = 0, dx_slot_ = 0, da_slot_ = 0;  // per image in a work buffer
  std::size_t bf16_map_words_ = 0, dy_pair_words_ = 0;
  FloatBuffer zero_bias_, turned_;                        // input gradients have no bias
};

}  // namespace seegrasp::nn::detail
