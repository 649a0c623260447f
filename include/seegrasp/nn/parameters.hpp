#pragma once
// The network's trainable tensors. The same type holds the weights and the gradients (same names,
// same shapes), in a fixed order that is also the model file's:
//   features.{0,3,6,8,10}.{weight,bias}   branch convolutions (torchvision AlexNet names)
//   head.{0..L-1}.{weight,bias}           fully connected layers
// conv weight [out, in, kh, kw], linear weight [out, in], bias [out], PyTorch memory order.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/tensor.hpp"

namespace seegrasp::nn {

inline constexpr int kConvLayers = 5;
// torchvision's index of each convolution inside AlexNet's `features` Sequential.
inline constexpr std::array<int, kConvLayers> kConvModuleIndex = {0, 3, 6, 8, 10};

class Parameters {
 public:
  Parameters() = default;
  // All tensors of `architecture`, zero-filled. Throws ConfigError if it does not validate.
  explicit Parameters(const Architecture& architecture);

  // Every tensor in file order: conv 0..4 (weight, bias), then head 0..L-1 (weight, bias).
  std::span<Tensor> tensors() { return tensors_; }
  std::span<const Tensor> tensors() const { return tensors_; }
  std::size_t tensor_count() const { return tensors_.size(); }

  Tensor& conv_weight(int layer) { return tensors_[2 * layer]; }
  Tensor& conv_bias(int layer) { return tensors_[2 * layer + 1]; }
  Tensor& head_weight(int layer) { return tensors_[2 * (kConvLayers + layer)]; }
  Tensor& head_bias(int layer) { return tensors_[2 * (kConvLayers + layer) + 1]; }
  const Tensor& conv_weight(int layer) const { return tensors_[2 * layer]; }
  const Tensor& conv_bias(int layer) const { return tensors_[2 * layer + 1]; }
  const Tensor& head_weight(int layer) const { return tensors_[2 * (kConvLayers + layer)]; }
  const Tensor& head_bias(int layer) const { return tensors_[2 * (kConvLayers + layer) + 1]; }
  int head_layers() const { return static_cast<int>(tensors_.size()) / 2 - kConvLayers; }

  // nullptr when absent.
  Tensor* find(std::string_view name);
  const Tensor* find(std::string_view name) const;

  // Number of scalars over all tensors.
  std::int64_t element_count() const;
  // True when the other set has the same names and shapes.
  bool same_layout(const Parameters& other) const;
  // True when the tensors have the shapes `architecture` gives (allocates nothing).
  bool matches(const Architecture& architecture) const;

  void set_zero();
  // this += other (same layout, else ConfigError). Deterministic: element-wise.
  void add(const Parameters& other);
  // this *= factor.
  void scale(float factor);

 private:
  std::vector<Tensor> tensors_;
};

// Gradients have the weights' layout; the alias only documents intent.
using Gradients = Parameters;

}  // namespace seegrasp::nn
