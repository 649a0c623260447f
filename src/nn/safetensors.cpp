#include "seegrasp/nn/safetensors.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <utility>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/half.hpp"

// The format is little-endian; tensors are copied byte for byte into host floats.
static_assert(std::endian::native == std::endian::little, "safetensors I/O assumes little-endian");
static_assert(std::numeric_limits<float>::is_iec559 && std::numeric_limits<double>::is_iec559);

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

// Offset of the first byte that is not part of well-formed UTF-8 (RFC 3629: no overlong forms,
// no surrogates, nothing above U+10FFFF), or npos.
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

// A name or value quoted for an error message: control characters escaped, long text cut (at a
// character boundary) so that a hostile header cannot produce a megabyte-long message.
std::string shown(std::string_view text) {
  constexpr std::size_t kMaxShown = 120;
  std::string out = "\"";
  std::size_t shown = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (shown >= kMaxShown && (c & 0xC0) != 0x80) {
      out += "...(" + std::to_string(text.size()) + " bytes)";
      break;
    }
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7F) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\u00";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
    ++shown;
  }
  out += '"';
  return out;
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
  return "[" + std::to_string(begin) + ", " + std::to_string(end) + "]";
}

bool checked_mul(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  return !__builtin_mul_overflow(a, b, &out);
}

// Element count as the reference computes it: a left fold from 1 with overflow checks (so
// [2^63, 2^63, 0] overflows before reaching the 0, exactly as there).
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

// ---------------------------------------------------------------------------------------------
// The header parser: a SAX handler over nlohmann's lexer. It builds the typed header directly
// (no DOM), so it can refuse duplicate keys (nlohmann's DOM silently keeps one), wrong types and
// any nesting deeper than the format's three levels at the first offending token.

class HeaderParser final : public nlohmann::json_sax<nlohmann::json> {
 public:
  explicit HeaderParser(std::string_view source) : source_(source) {}

  Header take() { return std::move(header_); }

  bool null() override { return scalar("null"); }
  bool boolean(bool value) override { return scalar(value ? "true" : "false"); }
  bool number_integer(number_integer_t value) override {
    // nlohmann reports only numbers written with a '-' here; "-0" is a valid zero for serde too.
    if (value >= 0) return unsigned_value(static_cast<std::uint64_t>(value));
    return scalar(std::to_string(value));
  }
  bool number_unsigned(number_unsigned_t value) override { return unsigned_value(value); }
  bool number_float(number_float_t, const string_t& text) override {
    // Also where integers above 2^64-1 land: they are refused, never rounded.
    return scalar(std::string(text));
  }
  bool string(string_t& value) override {
    switch (state_) {
      case State::MetadataValue:
        header_.metadata.emplace(pending_key_, std::move(value));
        state_ = State::Metadata;
        return true;
      case State::TensorValue:
        if (field_ == Field::Dtype) {
          const auto dtype = dtype_from_name(value);
          if (!dtype) {
            tensor_fail("unknown dtype " + shown(value) + " (expected one of " + all_dtype_names() +
                        ")");
          }
          tensor_.dtype = *dtype;
          state_ = State::Tensor;
          return true;
        }
        break;
      default:
        break;
    }
    return scalar(shown(value));
  }
  bool binary(binary_t&) override { return scalar("binary data"); }

  bool start_object(std::size_t) override {
    switch (state_) {
      case State::Start:
        state_ = State::Root;
        return true;
      case State::RootValue:
        if (pending_is_metadata_) {
          state_ = State::Metadata;
        } else {
          tensor_ = TensorInfo{};
          tensor_.name = std::move(pending_key_);
          seen_dtype_ = seen_shape_ = seen_offsets_ = false;
          state_ = State::Tensor;
        }
        return true;
      default:
        return scalar("an object");
    }
  }

  bool start_array(std::size_t) override {
    if (state_ == State::TensorValue && field_ == Field::Shape) {
      state_ = State::Shape;
      return true;
    }
    if (state_ == State::TensorValue && field_ == Field::Offsets) {
      offsets_count_ = 0;
      state_ = State::Offsets;
      return true;
    }
    return scalar("an array");
  }

  bool key(string_t& key) override {
    switch (state_) {
      case State::Root:
        if (!root_keys_.insert(key).second) {
          if (key == "__metadata__") fail(source_, "\"__metadata__\" is defined twice");
          fail(source_, tensor_label(key) + " is defined twice");
        }
        pending_is_metadata_ = key == "__metadata__";
        pending_key_ = std::move(key);
        state_ = State::RootValue;
        return true;
      case State::Metadata:
        if (header_.metadata.count(key) != 0) {
          fail(source_, "__metadata__ key " + shown(key) + " is defined twice");
        }
        pending_key_ = std::move(key);
        state_ = State::MetadataValue;
        return true;
      case State::Tensor: {
        bool* seen = nullptr;
        if (key == "dtype") {
          field_ = Field::Dtype;
          seen = &seen_dtype_;
        } else if (key == "shape") {
          field_ = Field::Shape;
          seen = &seen_shape_;
        } else if (key == "data_offsets") {
          field_ = Field::Offsets;
          seen = &seen_offsets_;
        } else {
          tensor_fail("unknown field " + shown(key) +
                      " (expected exactly \"dtype\", \"shape\" and \"data_offsets\")");
        }
        if (*seen) tensor_fail("field " + shown(key) + " is given twice");
        *seen = true;
        state_ = State::TensorValue;
        return true;
      }
      default:
        // nlohmann only calls key() inside an object, and every object we enter is handled above.
        fail(source_, "internal error: unexpected JSON key " + shown(key));
    }
  }

  bool end_object() override {
    switch (state_) {
      case State::Root:
        state_ = State::Done;
        return true;
      case State::Metadata:
        state_ = State::Root;
        return true;
      case State::Tensor:
        finish_tensor();
        state_ = State::Root;
        return true;
      default:
        fail(source_, "internal error: unexpected end of JSON object");
    }
  }

  bool end_array() override {
    if (state_ == State::Shape) {
      state_ = State::Tensor;
      return true;
    }
    if (state_ == State::Offsets) {
      if (offsets_count_ != 2) {
        tensor_fail("data_offsets must have 2 entries [begin, end], found " +
                    std::to_string(offsets_count_));
      }
      state_ = State::Tensor;
      return true;
    }
    fail(source_, "internal error: unexpected end of JSON array");
  }

  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& error) override {
    // nlohmann's text: "[json.exception.parse_error.101] parse error at line 1, column 7: ...".
    std::string what = error.what();
    if (const auto bracket = what.find("] ");
        what.rfind("[json.", 0) == 0 && bracket != what.npos) {
      what.erase(0, bracket + 2);
    }
    constexpr std::size_t kMaxShown = 300;
    if (what.size() > kMaxShown) {
      std::size_t cut = kMaxShown;
      while (cut > 0 && (static_cast<unsigned char>(what[cut]) & 0xC0) == 0x80) --cut;
      what.resize(cut);
      what += "...";
    }
    fail(source_,
         "header is not valid JSON (byte " + std::to_string(position) + " of the header): " + what);
  }

 private:
  enum class State {
    Start,          // before the root object
    Root,           // inside the root object, expecting a key
    RootValue,      // after a root key
    Metadata,       // inside "__metadata__", expecting a key
    MetadataValue,  // after a metadata key
    Tensor,         // inside a tensor entry, expecting a field name
    TensorValue,    // after a field name
    Shape,          // inside "shape"
    Offsets,        // inside "data_offsets"
    Done,
  };
  enum class Field { Dtype, Shape, Offsets };

  [[noreturn]] void tensor_fail(const std::string& message) const {
    fail(source_, tensor_label(tensor_.name) + ": " + message);
  }

  bool unsigned_value(std::uint64_t value) {
    if (state_ == State::Shape) {
      tensor_.shape.push_back(value);
      return true;
    }
    if (state_ == State::Offsets) {
      if (offsets_count_ >= 2) {
        tensor_fail("data_offsets must have 2 entries [begin, end], found more");
      }
      (offsets_count_ == 0 ? tensor_.begin : tensor_.end) = value;
      ++offsets_count_;
      return true;
    }
    return scalar(std::to_string(value));
  }

  // A value of the wrong kind where `state_` expects something else: say what was expected.
  [[noreturn]] bool scalar(const std::string& found) {
    switch (state_) {
      case State::Start:
        // Unreachable: parse_header() checks the first byte is '{'.
        fail(source_, "header must be a JSON object, found " + found);
      case State::RootValue:
        if (pending_is_metadata_) {
          fail(source_, "__metadata__ must be an object of string values, found " + found);
        }
        fail(source_, tensor_label(pending_key_) +
                          ": entry must be an object {\"dtype\", \"shape\", \"data_offsets\"}, "
                          "found " +
                          found);
      case State::MetadataValue:
        fail(source_, "__metadata__ value for key " + shown(pending_key_) +
                          " must be a string, found " + found);
      case State::TensorValue:
        switch (field_) {
          case Field::Dtype:
            tensor_fail("dtype must be a string, found " + found);
          case Field::Shape:
            tensor_fail("shape must be an array of non-negative integers, found " + found);
          case Field::Offsets:
            tensor_fail("data_offsets must be an array [begin, end], found " + found);
        }
        break;
      case State::Shape:
        tensor_fail("shape[" + std::to_string(tensor_.shape.size()) +
                    "] must be a non-negative integer below 2^64, found " + found);
      case State::Offsets:
        if (offsets_count_ >= 2) {
          tensor_fail("data_offsets must have 2 entries [begin, end], found more");
        }
        tensor_fail("data_offsets[" + std::to_string(offsets_count_) +
                    "] must be a non-negative integer below 2^64, found " + found);
      default:
        break;
    }
    fail(source_, "internal error: unexpected JSON value " + found);
  }

  void finish_tensor() {
    if (!seen_dtype_) tensor_fail("missing field \"dtype\"");
    if (!seen_shape_) tensor_fail("missing field \"shape\"");
    if (!seen_offsets_) tensor_fail("missing field \"data_offsets\"");
    if (tensor_.end < tensor_.begin) {
      tensor_fail("data_offsets " + offsets_text(tensor_.begin, tensor_.end) +
                  " are reversed (end < begin)");
    }
    const DTypeEntry& dtype = entry_of(tensor_.dtype);
    const auto count = checked_element_count(tensor_.shape);
    if (!count) {
      tensor_fail("element count of shape " + shape_text(tensor_.shape) + " overflows 64 bits");
    }
    std::uint64_t bytes = 0;
    if (!checked_mul(*count, dtype.size, bytes)) {
      tensor_fail("byte size of shape " + shape_text(tensor_.shape) + " (" +
                  std::to_string(*count) + " elements) x " + std::string(dtype.name) + " (" +
                  std::to_string(dtype.size) + " bytes) overflows 64 bits");
    }
    const std::uint64_t range = tensor_.end - tensor_.begin;
    if (bytes != range) {
      tensor_fail("shape " + shape_text(tensor_.shape) + " of " + std::string(dtype.name) +
                  " needs " + std::to_string(bytes) + " bytes, but data_offsets " +
                  offsets_text(tensor_.begin, tensor_.end) + " cover " + std::to_string(range));
    }
    header_.tensors.push_back(std::move(tensor_));
    tensor_ = TensorInfo{};
  }

  std::string_view source_;
  Header header_;
  State state_ = State::Start;
  std::set<std::string, std::less<>> root_keys_;
  std::string pending_key_;
  bool pending_is_metadata_ = false;
  TensorInfo tensor_;
  Field field_ = Field::Dtype;
  bool seen_dtype_ = false, seen_shape_ = false, seen_offsets_ = false;
  int offsets_count_ = 0;
};

// Checks what the 8-byte prefix declares against the real file size; returns the buffer size.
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
  return value;  // little-endian host (static_assert above)
}

std::string errno_text() { return std::strerror(errno); }

// ------------------------------------------------------------------------------- conversions

void convert_to_f32(DType dtype, const unsigned char* in, std::size_t count, float* out) {
  switch (dtype) {
    case DType::F32:
      std::memcpy(out, in, count * 4);
      return;
    case DType::F64:
      for (std::size_t i = 0; i < count; ++i) {
        double value;
        std::memcpy(&value, in + 8 * i, 8);
        out[i] = static_cast<float>(value);  // IEEE round to nearest; beyond float range -> inf
      }
      return;
    case DType::F16:
    case DType::Bf16:
      for (std::size_t i = 0; i < count; ++i) {
        std::uint16_t bits;
        std::memcpy(&bits, in + 2 * i, 2);
        out[i] = dtype == DType::F16 ? f16_to_f32(bits) : bf16_to_f32(bits);
      }
      return;
    default:
      break;
  }
  throw ConfigError("safetensors: internal error: no float conversion for " +
                    std::string(dtype_name(dtype)));
}

bool readable_as_f32(DType dtype) {
  return dtype == DType::F32 || dtype == DType::F64 || dtype == DType::F16 || dtype == DType::Bf16;
}

// --------------------------------------------------------------------------------- writing

[[noreturn]] void config_fail(const std::string& message) {
  throw ConfigError("safetensors::serialize: " + message);
}

// Validates the tensors and returns the padded JSON header (not the prefix).
std::string make_header(std::span<const TensorToWrite> tensors,
                        const std::map<std::string, std::string>& metadata) {
  nlohmann::ordered_json root = nlohmann::ordered_json::object();
  if (!metadata.empty()) {
    auto& meta = root["__metadata__"] = nlohmann::ordered_json::object();
    for (const auto& [key, value] : metadata) {
      if (first_invalid_utf8(key) != std::string_view::npos) {
        config_fail("metadata key " + shown(key) + " is not valid UTF-8");
      }
      if (first_invalid_utf8(value) != std::string_view::npos) {
        config_fail("metadata value for key " + shown(key) + " is not valid UTF-8");
      }
      meta[key] = value;
    }
  }
  std::set<std::string_view> names;
  std::uint64_t offset = 0;
  for (const auto& tensor : tensors) {
    const std::string label = tensor_label(tensor.name);
    if (tensor.name == "__metadata__") config_fail("a tensor cannot be named \"__metadata__\"");
    if (first_invalid_utf8(tensor.name) != std::string_view::npos) {
      config_fail(label + ": name is not valid UTF-8");
    }
    if (!names.insert(tensor.name).second) config_fail(label + " is given twice");
    if (tensor.dtype != DType::F32 && tensor.dtype != DType::Bf16) {
      config_fail(label + ": dtype " + std::string(dtype_name(tensor.dtype)) +
                  " cannot be written (expected F32 or BF16)");
    }
    const auto count = checked_element_count(tensor.shape);
    if (!count)
      config_fail(label + ": element count of shape " + shape_text(tensor.shape) +
                  " overflows 64 bits");
    if (*count != tensor.data.size()) {
      config_fail(label + ": data has " + std::to_string(tensor.data.size()) + " values, shape " +
                  shape_text(tensor.shape) + " needs " + std::to_string(*count));
    }
    const std::uint64_t bytes = *count * dtype_size(tensor.dtype);  // <= data.size() * 4
    auto& entry = root[tensor.name] = nlohmann::ordered_json::object();
    entry["dtype"] = dtype_name(tensor.dtype);
    entry["shape"] = tensor.shape;
    entry["data_offsets"] = nlohmann::ordered_json::array({offset, offset + bytes});
    offset += bytes;
  }
  std::string json = root.dump();
  json.append((8 - json.size() % 8) % 8, ' ');  // buffer starts 8-byte aligned, as the reference
  return json;
}

// Emits the file's bytes in pieces to `sink`, converting BF16 in bounded chunks.
void emit(std::span<const TensorToWrite> tensors,
          const std::map<std::string, std::string>& metadata,
          const std::function<void(const char*, std::size_t)>& sink) {
  const std::string header = make_header(tensors, metadata);
  const std::uint64_t n = header.size();
  sink(reinterpret_cast<const char*>(&n), sizeof n);
  sink(header.data(), header.size());
  std::vector<std::uint16_t> chunk;
  for (const auto& tensor : tensors) {
    if (tensor.dtype == DType::F32) {
      sink(reinterpret_cast<const char*>(tensor.data.data()), tensor.data.size_bytes());
      continue;
    }
    constexpr std::size_t kChunk = 1 << 16;
    for (std::size_t start = 0; start < tensor.data.size(); start += kChunk) {
      const std::size_t count = std::min(kChunk, tensor.data.size() - start);
      chunk.resize(count);
      for (std::size_t i = 0; i < count; ++i) chunk[i] = f32_to_bf16(tensor.data[start + i]);
      sink(reinterpret_cast<const char*>(chunk.data()), count * 2);
    }
  }
}

}  // namespace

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

Header parse_header(std::string_view json, std::uint64_t buffer_bytes, std::string_view source) {
  if (json.size() > kMaxHeaderBytes) {
    fail(source, "header length " + std::to_string(json.size()) + " exceeds the limit of " +
                     std::to_string(kMaxHeaderBytes) + " bytes");
  }
  if (const auto bad = first_invalid_utf8(json); bad != std::string_view::npos) {
    fail(source, "header is not valid UTF-8 (byte " + std::to_string(bad) + " of the header)");
  }
  if (json.empty() || json.front() != '{') {
    fail(source, "header must start with '{' (a JSON object), found " +
                     (json.empty() ? std::string("an empty header") : shown(json.substr(0, 1))));
  }

  HeaderParser parser(source);
  // strict: only whitespace (the writer's padding) may follow the object.
  nlohmann::json::sax_parse(json.begin(), json.end(), &parser, nlohmann::json::input_format_t::json,
                            /*strict=*/true, /*ignore_comments=*/false);
  Header header = parser.take();

  std::sort(header.tensors.begin(), header.tensors.end(),
            [](const TensorInfo& a, const TensorInfo& b) {
              if (a.begin != b.begin) return a.begin < b.begin;
              if (a.end != b.end) return a.end < b.end;
              return a.name < b.name;
            });
  // Sorted by offsets, the reference's rule "each tensor begins where the previous one ends" is
  // checked pairwise; we split its single error into out-of-range, overlap and hole.
  std::uint64_t covered = 0;
  const TensorInfo* previous = nullptr;
  for (const auto& tensor : header.tensors) {
    if (tensor.end > buffer_bytes) {
      fail(source, tensor_label(tensor.name) + ": data_offsets " +
                       offsets_text(tensor.begin, tensor.end) + " end past the " +
                       std::to_string(buffer_bytes) +
                       "-byte buffer (offsets out of range, or the file is truncated)");
    }
    if (tensor.begin < covered) {
      fail(source, tensor_label(tensor.name) + " at " + offsets_text(tensor.begin, tensor.end) +
                       " overlaps " + tensor_label(previous->name) + " at " +
                       offsets_text(previous->begin, previous->end));
    }
    if (tensor.begin > covered) {
      fail(source, "hole of " + std::to_string(tensor.begin - covered) +
                       " bytes in the buffer: " + tensor_label(tensor.name) + " begins at " +
                       std::to_string(tensor.begin) + " but " +
                       (previous ? tensor_label(previous->name) + " ends at "
                                 : std::string("the buffer starts at ")) +
                       std::to_string(covered));
    }
    covered = tensor.end;
    previous = &tensor;
  }
  if (covered != buffer_bytes) {
    fail(source,
         std::to_string(buffer_bytes - covered) +
             " trailing bytes in the buffer are not covered by any tensor (tensors end at " +
             std::to_string(covered) + ", the buffer is " + std::to_string(buffer_bytes) +
             " bytes)");
  }
  return header;
}

Header parse(std::span<const std::byte> file, std::string_view source) {
  check_file_size(file.size(), source);
  const std::uint64_t n = read_u64_le(reinterpret_cast<const unsigned char*>(file.data()));
  const std::uint64_t buffer_bytes = check_prefix(file.size(), n, source);
  const std::string_view json(reinterpret_cast<const char*>(file.data()) + kPrefixBytes,
                              static_cast<std::size_t>(n));
  return parse_header(json, buffer_bytes, source);
}

// ---------------------------------------------------------------------------------- Reader

struct Reader::OpenFile {
  int fd = -1;
  explicit OpenFile(int descriptor) : fd(descriptor) {}
  OpenFile(const OpenFile&) = delete;
  OpenFile& operator=(const OpenFile&) = delete;
  ~OpenFile() {
    if (fd >= 0) ::close(fd);
  }
};

namespace {

// Reads exactly `size` bytes at `offset`; false if the file ended first. Throws FileError.
bool read_at(int fd, std::uint64_t offset, void* out, std::size_t size,
             const std::filesystem::path& path) {
  auto* bytes = static_cast<char*>(out);
  while (size > 0) {
    const ssize_t got = ::pread(fd, bytes, size, static_cast<off_t>(offset));
    if (got < 0) {
      if (errno == EINTR) continue;
      throw FileError(path.string() + ": read failed at byte " + std::to_string(offset) + ": " +
                      errno_text());
    }
    if (got == 0) return false;
    bytes += got;
    offset += static_cast<std::uint64_t>(got);
    size -= static_cast<std::size_t>(got);
  }
  return true;
}

}  // namespace

Reader Reader::open(const std::filesystem::path& path) {
  const std::string source = path.string();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw FileError(source + ": cannot open: " + errno_text());
  auto file = std::make_shared<const OpenFile>(fd);

  struct stat info {};
  if (::fstat(fd, &info) != 0) throw FileError(source + ": cannot stat: " + errno_text());
  if (!S_ISREG(info.st_mode)) throw FileError(source + ": not a regular file");
  const auto file_bytes = static_cast<std::uint64_t>(info.st_size);

  check_file_size(file_bytes, source);
  unsigned char prefix[kPrefixBytes];
  if (!read_at(fd, 0, prefix, sizeof prefix, path)) {
    throw FileError(source + ": file shrank while being opened");
  }
  const std::uint64_t n = read_u64_le(prefix);
  const std::uint64_t buffer_bytes = check_prefix(file_bytes, n, source);  // before allocating n

  std::string json(static_cast<std::size_t>(n), '\0');
  if (!read_at(fd, kPrefixBytes, json.data(), json.size(), path)) {
    throw FileError(source + ": file shrank while its header was read");
  }

  Reader reader;
  reader.header_ = parse_header(json, buffer_bytes, source);
  reader.path_ = path;
  reader.buffer_start_ = kPrefixBytes + n;
  reader.buffer_bytes_ = buffer_bytes;
  reader.file_ = std::move(file);
  return reader;
}

void Reader::read_f32(const TensorInfo& tensor, std::span<float> out) const {
  const std::string source = path_.string();
  if (!file_) throw FileError("safetensors::Reader: read_f32 on a reader with no open file");
  const std::string label = tensor_label(tensor.name);
  if (!readable_as_f32(tensor.dtype)) {
    fail(source, label + " has dtype " + std::string(dtype_name(tensor.dtype)) +
                     ", which cannot be read as float32 (supported: F32, F16, BF16, F64)");
  }
  const std::uint64_t count = tensor.element_count();
  if (out.size() != count) {
    fail(source, label + " has " + std::to_string(count) + " elements (shape " +
                     shape_text(tensor.shape) + "), but the output holds " +
                     std::to_string(out.size()));
  }
  // Guards against a TensorInfo that did not come from this file's header.
  const std::size_t element_bytes = dtype_size(tensor.dtype);
  if (tensor.end < tensor.begin || tensor.end > buffer_bytes_ ||
      tensor.end - tensor.begin != count * element_bytes) {
    fail(source, label + ": data_offsets " + offsets_text(tensor.begin, tensor.end) +
                     " do not describe this file's " + std::to_string(buffer_bytes_) +
                     "-byte buffer (TensorInfo from another header?)");
  }
  const auto read_or_fail = [&](std::uint64_t offset, void* to, std::size_t size) {
    if (!read_at(file_->fd, buffer_start_ + offset, to, size, path_)) {
      throw FileError(source + ": " + label + ": file is shorter than when it was opened");
    }
  };
  if (tensor.dtype == DType::F32) {
    read_or_fail(tensor.begin, out.data(), out.size_bytes());
    return;
  }
  constexpr std::size_t kChunkElements = 1 << 15;
  std::vector<unsigned char> chunk(std::min<std::uint64_t>(count, kChunkElements) * element_bytes);
  for (std::size_t start = 0; start < count; start += kChunkElements) {
    const std::size_t n = std::min<std::size_t>(kChunkElements, count - start);
    read_or_fail(tensor.begin + start * element_bytes, chunk.data(), n * element_bytes);
    convert_to_f32(tensor.dtype, chunk.data(), n, out.data() + start);
  }
}

std::vector<float> Reader::read_f32(std::string_view name) const {
  const TensorInfo* tensor = header_.find(name);
  if (!tensor) {
    std::string names;
    for (std::size_t i = 0; i < header_.tensors.size() && i < 8; ++i) {
      names += (i ? ", " : "") + header_.tensors[i].name;
    }
    if (header_.tensors.size() > 8) names += ", ...";
    fail(path_.string(), "no " + tensor_label(name) + " in the file (it has " +
                             std::to_string(header_.tensors.size()) + " tensors" +
                             (names.empty() ? std::string() : ": " + names) + ")");
  }
  std::vector<float> out(static_cast<std::size_t>(tensor->element_count()));
  read_f32(*tensor, out);
  return out;
}

// ---------------------------------------------------------------------------------- writing

std::string serialize(std::span<const TensorToWrite> tensors,
                      const std::map<std::string, std::string>& metadata) {
  std::string out;
  emit(tensors, metadata, [&](const char* data, std::size_t size) { out.append(data, size); });
  return out;
}

void write(const std::filesystem::path& path, std::span<const TensorToWrite> tensors,
           const std::map<std::string, std::string>& metadata) {
  make_header(tensors, metadata);  // ConfigError before any file is created
  write_file_atomically_with(path, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw FileError(path.string() + ": cannot create " + temporary.string() + ": " +
                      errno_text());
    }
    emit(tensors, metadata, [&](const char* data, std::size_t size) {
      out.write(data, static_cast<std::streamsize>(size));
    });
    out.flush();
    if (!out) throw FileError(path.string() + ": write failed (disk full?): " + errno_text());
  });
}

}  // namespace seegrasp::nn::safetensors
