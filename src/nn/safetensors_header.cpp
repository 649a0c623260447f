// Parsing a safetensors header: the JSON object of tensor entries and metadata, checked as the
// reference implementation checks it (and a little stricter: duplicate keys, holes and overlaps
// are refused with their own messages).
#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>

#include "safetensors_format.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::nn::safetensors {
using namespace detail;

namespace {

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
    const std::string_view dtype = dtype_name(tensor_.dtype);
    const std::size_t dtype_bytes = dtype_size(tensor_.dtype);
    const auto count = checked_element_count(tensor_.shape);
    if (!count) {
      tensor_fail("element count of shape " + shape_text(tensor_.shape) + " overflows 64 bits");
    }
    std::uint64_t bytes = 0;
    if (!checked_mul(*count, dtype_bytes, bytes)) {
      tensor_fail("byte size of shape " + shape_text(tensor_.shape) + " (" +
                  std::to_string(*count) + " elements) x " + std::string(dtype) + " (" +
                  std::to_string(dtype_bytes) + " bytes) overflows 64 bits");
    }
    const std::uint64_t range = tensor_.end - tensor_.begin;
    if (bytes != range) {
      tensor_fail("shape " + shape_text(tensor_.shape) + " of " + std::string(dtype) +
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

}  // namespace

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

}  // namespace seegrasp::nn::safetensors
