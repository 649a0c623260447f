#include "safetensors_format.hpp"

#include <array>
#include <bit>
#include <cerrno>
#include <cstring>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/untrusted_text.hpp"

namespace seegrasp::nn::safetensors {
namespace {

struct DTypeEntry {
  DType dtype;
  std::string_view name;
  std::size_t size;
};

constexpr std::array<DTypeEntry, 15> kDTypes = {{
    {DType::Bool, "BOOL", 1},
    {DType::U8, "U8", 1},
    {DType::I8, "I8", 1},
    {DType::I16, "I16", 2},
    {DType::U16, "U16", 2},
    {DType::F16, "F16", 2},
    {DType::Bf16, "BF16", 2},
    {DType::I32, "I32", 4},
    {DType::U32, "U32", 4},
    {DType::F32, "F32", 4},
    {DType::F64, "F64", 8},
    {DType::I64, "I64", 8},
    {DType::U64, "U64", 8},
    {DType::F8E5M2, "F8_E5M2", 1},
    {DType::F8E4M3, "F8_E4M3", 1},
}};

const DTypeEntry& entry_of(DType dtype) {
  for (const auto& entry : kDTypes) {
    if (entry.dtype == dtype) return entry;
  }
  throw ConfigError("safetensors: invalid DType value " + std::to_string(static_cast<int>(dtype)));
}

}  // namespace

namespace detail {

bool checked_mul(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  return !__builtin_mul_overflow(a, b, &out);
}

std::optional<DType> dtype_from_name(std::string_view name) {
  for (const auto& entry : kDTypes) {
    if (entry.name == name) return entry.dtype;
  }
  return std::nullopt;
}

std::string all_dtype_names() {
  std::string out;
  for (const auto& entry : kDTypes) {
    if (!out.empty()) out += ", ";
    out += entry.name;
  }
  return out;
}

std::size_t first_invalid_utf8(std::string_view text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = s[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;  // overlong
      if (c == 0xED) hi = 0x9F;  // UTF-16 surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;  // overlong
      if (c == 0xF4) hi = 0x8F;  // above U+10FFFF
    } else {
      return i;
    }
    if (i + len > n) return i;
    if (s[i + 1] < lo || s[i + 1] > hi) return i;
    for (std::size_t k = 2; k < len; ++k) {
      if (s[i + k] < 0x80 || s[i + k] > 0xBF) return i;
    }
    i += len;
  }
  return std::string_view::npos;
}

std::string shown(std::string_view text) {
  // Names are cut shorter than other values: a message may quote several.
  return quoted_for_message(text, 120);
}

std::string shape_text(const std::vector<std::uint64_t>& shape) {
  std::string out = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) out += ',';
    if (i == 16 && shape.size() > 17) {
      out += "...(" + std::to_string(shape.size()) + " dims)";
      break;
    }
    out += std::to_string(shape[i]);
  }
  return out + "]";
}

std::string offsets_text(std::uint64_t begin, std::uint64_t end) {
  // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive: its bug 105329) about
  // "[" + std::string once this is no longer inlined into its callers.
  std::string out = "[";
  out += std::to_string(begin);
  out += ", ";
  out += std::to_string(end);
  out += ']';
  return out;
}

std::optional<std::uint64_t> checked_element_count(const std::vector<std::uint64_t>& shape) {
  std::uint64_t count = 1;
  for (const std::uint64_t dim : shape) {
    if (!checked_mul(count, dim, count)) return std::nullopt;
  }
  return count;
}

[[noreturn]] void fail(std::string_view source, const std::string& message) {
  throw FormatError(std::string(source) + ": " + message);
}

std::string tensor_label(std::string_view name) { return "tensor " + shown(name); }

std::uint64_t check_prefix(std::uint64_t file_bytes, std::uint64_t header_bytes,
                           std::string_view source) {
  if (header_bytes > kMaxHeaderBytes) {
    fail(source, "header length " + std::to_string(header_bytes) + " exceeds the limit of " +
                     std::to_string(kMaxHeaderBytes) + " bytes");
  }
  if (header_bytes > file_bytes - kPrefixBytes) {
    fail(source, "header length " + std::to_string(header_bytes) +
                     " runs past the end of the file (" + std::to_string(file_bytes) +
                     " bytes, so at most " + std::to_string(file_bytes - kPrefixBytes) +
                     " header bytes)");
  }
  return file_bytes - kPrefixBytes - header_bytes;
}

void check_file_size(std::uint64_t file_bytes, std::string_view source) {
  if (file_bytes < kPrefixBytes) {
    fail(source, "file is " + std::to_string(file_bytes) +
                     " bytes, shorter than the 8-byte length prefix of a safetensors file");
  }
}

std::uint64_t read_u64_le(const unsigned char* bytes) {
  std::uint64_t value = 0;
  std::memcpy(&value, bytes, sizeof value);
  return value;  // little-endian host (static_assert in safetensors.cpp)
}

std::string errno_text() { return std::strerror(errno); }

}  // namespace detail

using namespace detail;

// ---------------------------------------------------------------------------------- public

std::string_view dtype_name(DType dtype) { return entry_of(dtype).name; }
std::size_t dtype_size(DType dtype) { return entry_of(dtype).size; }

std::uint64_t TensorInfo::element_count() const {
  const auto count = checked_element_count(shape);
  if (!count) {
    throw FormatError(tensor_label(name) + ": element count of shape " + shape_text(shape) +
                      " overflows 64 bits");
  }
  return *count;
}

const TensorInfo* Header::find(std::string_view name) const {
  for (const auto& tensor : tensors) {
    if (tensor.name == name) return &tensor;
  }
  return nullptr;
}

}  // namespace seegrasp::nn::safetensors
