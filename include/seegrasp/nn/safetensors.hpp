#pragma once
// Reading and writing safetensors files (https://github.com/huggingface/safetensors, format
// summary in docs/model_format.md).
//
// Layout: an 8-byte little-endian u64 N, N bytes of UTF-8 JSON, then the byte buffer. The JSON
// maps each tensor name to {"dtype", "shape", "data_offsets": [begin, end]} (offsets relative to
// the buffer), plus an optional "__metadata__" object of string -> string.
//
// The reader applies every rejection rule of the reference implementation, each with its own
// message that names the file and the tensor: header larger than 100 MB or than the file, header
// not valid UTF-8 JSON, not an object, unknown dtype, offsets out of range or reversed,
// overlapping tensors, holes in the buffer, element count x dtype size != byte range (with
// overflow-checked arithmetic), duplicate names, a metadata value that is not a string. Values
// are not checked here (NaN is legal in the format); the model loader refuses non-finite weights.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace seegrasp::nn::safetensors {

enum class DType { BOOL, U8, I8, I16, U16, F16, BF16, I32, U32, F32, F64, I64, U64 };

std::string_view dtype_name(DType dtype);   // "F32", ...
std::size_t dtype_size(DType dtype);        // bytes per element

struct TensorInfo {
  std::string name;
  DType dtype = DType::F32;
  std::vector<std::uint64_t> shape;
  std::uint64_t begin = 0;  // byte offset into the buffer
  std::uint64_t end = 0;    // one past the last byte
  std::uint64_t element_count() const;
};

struct Header {
  std::map<std::string, std::string> metadata;
  std::vector<TensorInfo> tensors;  // sorted by begin offset
  const TensorInfo* find(std::string_view name) const;  // nullptr if absent
};

// Limits applied before any large allocation.
inline constexpr std::uint64_t kMaxHeaderBytes = 100'000'000;

// Validates a header's JSON against a buffer of `buffer_bytes`. `source` names the file in
// messages. Throws FormatError. Pure and allocation-bounded: the entry point for fuzzing.
Header parse_header(std::string_view json, std::uint64_t buffer_bytes, std::string_view source);

// Validates a complete in-memory file (prefix + header + buffer). Throws FormatError.
Header parse(std::span<const std::byte> file, std::string_view source);

// A file opened for reading: the header is parsed and validated at open; tensor data is read on
// demand, so a 400 MB model never sits in memory twice.
class Reader {
 public:
  // Throws FileError (cannot open/read) or FormatError (malformed), naming `path`.
  static Reader open(const std::filesystem::path& path);

  const std::filesystem::path& path() const { return path_; }
  const Header& header() const { return header_; }
  const std::map<std::string, std::string>& metadata() const { return header_.metadata; }

  // Reads a tensor converted to float32 (F32, F16, BF16 and F64 are converted; other dtypes
  // throw FormatError). `out.size()` must equal the element count (else FormatError).
  void read_f32(const TensorInfo& tensor, std::span<float> out) const;
  std::vector<float> read_f32(std::string_view name) const;  // FormatError if absent

 private:
  std::filesystem::path path_;
  Header header_;
  std::uint64_t buffer_start_ = 0;  // file offset of the byte buffer
};

// One tensor to write, float32 data in row-major (PyTorch) order.
struct TensorToWrite {
  std::string name;
  std::vector<std::uint64_t> shape;
  std::span<const float> data;
  DType dtype = DType::F32;  // F32 or BF16 (rounded to nearest even)
};

// Serialises tensors (in the given order) and metadata into safetensors bytes. Throws ConfigError
// on duplicate names or data whose size does not match its shape.
std::string serialize(std::span<const TensorToWrite> tensors,
                      const std::map<std::string, std::string>& metadata);

// serialize() + write_file_atomically(). Throws FileError naming `path`.
void write(const std::filesystem::path& path, std::span<const TensorToWrite> tensors,
           const std::map<std::string, std::string>& metadata);

}  // namespace seegrasp::nn::safetensors
