// libFuzzer target for the safetensors parser. Build with -DSEEGRASP_FUZZ=ON and clang
// (tests/nn/CMakeLists.txt), then run, e.g.:
//   build-fuzz/fuzz_safetensors -max_total_time=60 tests/nn/fuzz_corpus
// Any exception other than seegrasp::Error, any sanitizer report, or a header accepted in
// violation of the format's invariants (checked below) is a crash.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/safetensors.hpp"

namespace {

namespace st = seegrasp::nn::safetensors;

// What an accepted header promises: tensors sorted, contiguous from 0 to the buffer's end, each
// byte range equal to its element count x dtype size, each findable by name.
void check_invariants(const st::Header& header, std::uint64_t buffer_bytes) {
  std::uint64_t covered = 0;
  for (const auto& tensor : header.tensors) {
    if (tensor.begin != covered || tensor.end < tensor.begin) __builtin_trap();
    std::uint64_t bytes = 0;
    if (__builtin_mul_overflow(tensor.element_count(), st::dtype_size(tensor.dtype), &bytes)) {
      __builtin_trap();
    }
    if (bytes != tensor.end - tensor.begin) __builtin_trap();
    const st::TensorInfo* found = header.find(tensor.name);
    if (found == nullptr || found->name != tensor.name) __builtin_trap();
    covered = tensor.end;
  }
  if (covered != buffer_bytes) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> file(reinterpret_cast<const std::byte*>(data), size);
  // A whole file: prefix, header, buffer.
  try {
    const st::Header header = st::parse(file, "fuzz-input");
    std::uint64_t n = 0;
    for (int i = 7; i >= 0; --i) n = (n << 8) | data[i];
    check_invariants(header, size - 8 - n);
  } catch (const seegrasp::Error&) {
  }
  // The same bytes as a bare header, so mutations of the JSON grammar need no valid prefix.
  try {
    const std::string_view json(reinterpret_cast<const char*>(data), size);
    const st::Header header = st::parse_header(json, 64, "fuzz-header");
    check_invariants(header, 64);
  } catch (const seegrasp::Error&) {
  }
  return 0;
}
