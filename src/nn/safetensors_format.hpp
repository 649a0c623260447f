#pragma once
// What the safetensors header parser (safetensors_header.cpp) and the reader/writer
// (safetensors.cpp) share: the dtype table, bounded quoting of hostile text for error messages,
// UTF-8 and element-count checks, and the 8-byte length prefix. Private to src/nn.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/nn/safetensors.hpp"

namespace seegrasp::nn::safetensors::detail {

std::optional<DType> dtype_from_name(std::string_view name);
std::string all_dtype_names();  // "BOOL, U8, ..." for error messages

// Offset of the first byte that is not part of well-formed UTF-8 (RFC 3629: no overlong forms,
// no surrogates, nothing above U+10FFFF), or npos.
std::size_t first_invalid_utf8(std::string_view text);
// A name or value quoted for an error message: control characters escaped, long text cut (at a
// character boundary) so that a hostile header cannot produce a megabyte-long message.
std::string shown(std::string_view text);
std::string shape_text(const std::vector<std::uint64_t>& shape);
std::string offsets_text(std::uint64_t begin, std::uint64_t end);
std::string tensor_label(std::string_view name);  // tensor "name", quoted as shown() does
bool checked_mul(std::uint64_t a, std::uint64_t b, std::uint64_t& out);  // false on overflow
// Element count as the reference computes it: a left fold from 1 with overflow checks (so
// [2^63, 2^63, 0] overflows before reaching the 0, exactly as there).
std::optional<std::uint64_t> checked_element_count(const std::vector<std::uint64_t>& shape);

[[noreturn]] void fail(std::string_view source, const std::string& message);  // FormatError

// Checks what the 8-byte prefix declares against the real file size; returns the buffer size.
std::uint64_t check_prefix(std::uint64_t file_bytes, std::uint64_t header_bytes,
                           std::string_view source);
void check_file_size(std::uint64_t file_bytes, std::string_view source);
std::uint64_t read_u64_le(const unsigned char* bytes);
std::string errno_text();

}  // namespace seegrasp::nn::safetensors::detail
