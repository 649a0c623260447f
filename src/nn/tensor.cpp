#include "seegrasp/nn/tensor.hpp"

namespace seegrasp::nn {

std::string shape_string(std::span<const std::int64_t> shape) {
  std::string out = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) out += ",";
    out += std::to_string(shape[i]);
  }
  return out + "]";
}

std::string Tensor::shape_string() const { return nn::shape_string(shape); }

}  // namespace seegrasp::nn
