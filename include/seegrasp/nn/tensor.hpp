#pragma once
// Float storage for the network: 64-byte aligned buffers (one AVX-512 register, one cache line)
// and a named, shaped tensor in PyTorch's row-major memory order.
#include <cstddef>
#include <cstdint>
#include <new>
#include <span>
#include <string>
#include <vector>

namespace seegrasp::nn {

// Allocator returning 64-byte aligned memory, so vector kernels never split a cache line.
template <typename T>
struct AlignedAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlignment{64};
  AlignedAllocator() noexcept = default;
  template <typename U>
  AlignedAllocator(const AlignedAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlignment)); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, kAlignment); }
  template <typename U>
  bool operator==(const AlignedAllocator<U>&) const noexcept {
    return true;
  }
};

using FloatBuffer = std::vector<float, AlignedAllocator<float>>;

// A named float32 tensor. `shape` is PyTorch's (conv weight [out, in, kh, kw], linear weight
// [out, in], bias [out]); `values` holds shape's product elements in row-major order.
struct Tensor {
  std::string name;
  std::vector<std::int64_t> shape;
  FloatBuffer values;

  std::size_t size() const { return values.size(); }
  float* data() { return values.data(); }
  const float* data() const { return values.data(); }
  std::span<float> span() { return {values.data(), values.size()}; }
  std::span<const float> span() const { return {values.data(), values.size()}; }
  // "[64,3,11,11]", for messages.
  std::string shape_string() const;
};

// "[64,3,11,11]" for any shape, for messages.
std::string shape_string(std::span<const std::int64_t> shape);

}  // namespace seegrasp::nn
