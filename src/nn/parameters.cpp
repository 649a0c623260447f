#include "seegrasp/nn/parameters.hpp"

#include <algorithm>

#include "seegrasp/core/error.hpp"

namespace seegrasp::nn {
namespace {

Tensor make_tensor(std::string name, std::vector<std::int64_t> shape) {
  std::int64_t count = 1;
  for (const auto d : shape) count *= d;
  Tensor tensor{std::move(name), std::move(shape), FloatBuffer(static_cast<std::size_t>(count))};
  return tensor;
}

}  // namespace

Parameters::Parameters(const Architecture& architecture) {
  architecture.validate();
  static constexpr int kKernels[kConvLayers] = {11, 5, 3, 3, 3};
  const auto channels = architecture.branch_channels();
  int in = architecture.input_channels();
  for (int i = 0; i < kConvLayers; ++i) {
    const std::string prefix = "features." + std::to_string(kConvModuleIndex[i]);
    tensors_.push_back(
        make_tensor(prefix + ".weight", {channels[i], in, kKernels[i], kKernels[i]}));
    tensors_.push_back(make_tensor(prefix + ".bias", {channels[i]}));
    in = channels[i];
  }
  for (int l = 0; l < architecture.head_layers(); ++l) {
    const std::string prefix = "head." + std::to_string(l);
    tensors_.push_back(
        make_tensor(prefix + ".weight", {architecture.head_out(l), architecture.head_in(l)}));
    tensors_.push_back(make_tensor(prefix + ".bias", {architecture.head_out(l)}));
  }
}

Tensor* Parameters::find(std::string_view name) {
  for (auto& t : tensors_) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

const Tensor* Parameters::find(std::string_view name) const {
  return const_cast<Parameters*>(this)->find(name);
}

std::int64_t Parameters::element_count() const {
  std::int64_t count = 0;
  for (const auto& t : tensors_) count += static_cast<std::int64_t>(t.size());
  return count;
}

bool Parameters::same_layout(const Parameters& other) const {
  if (tensors_.size() != other.tensors_.size()) return false;
  for (std::size_t i = 0; i < tensors_.size(); ++i) {
    if (tensors_[i].name != other.tensors_[i].name ||
        tensors_[i].shape != other.tensors_[i].shape) {
      return false;
    }
  }
  return true;
}

bool Parameters::matches(const Architecture& a) const {
  static constexpr int kKernels[kConvLayers] = {11, 5, 3, 3, 3};
  if (static_cast<int>(tensors_.size()) != 2 * (kConvLayers + a.head_layers())) return false;
  const auto channels = a.branch_channels();
  const auto is = [](const Tensor& t, std::initializer_list<std::int64_t> shape) {
    return std::equal(t.shape.begin(), t.shape.end(), shape.begin(), shape.end());
  };
  std::int64_t in = a.input_channels();
  for (int i = 0; i < kConvLayers; ++i) {
    if (!is(conv_weight(i), {channels[i], in, kKernels[i], kKernels[i]}) ||
        !is(conv_bias(i), {channels[i]})) {
      return false;
    }
    in = channels[i];
  }
  for (int l = 0; l < a.head_layers(); ++l) {
    if (!is(head_weight(l), {a.head_out(l), a.head_in(l)}) || !is(head_bias(l), {a.head_out(l)})) {
      return false;
    }
  }
  return true;
}

void Parameters::set_zero() {
  for (auto& t : tensors_) std::fill(t.values.begin(), t.values.end(), 0.0f);
}

void Parameters::add(const Parameters& other) {
  if (!same_layout(other)) throw ConfigError("Parameters::add: the two sets differ in layout");
  for (std::size_t i = 0; i < tensors_.size(); ++i) {
    float* dst = tensors_[i].data();
    const float* src = other.tensors_[i].data();
    for (std::size_t j = 0; j < tensors_[i].size(); ++j) dst[j] += src[j];
  }
}

void Parameters::scale(float factor) {
  for (auto& t : tensors_) {
    for (auto& v : t.values) v *= factor;
  }
}

}  // namespace seegrasp::nn
