#pragma once
// Reading and writing safetensors files (https://github.com/huggingface/safetensors, format
// summary in docs/model_format.md).
//
// Layout: an 8-byte little-endian u64 N, N bytes of UTF-8 JSON, then the byte buffer. The JSON
// maps each tensor name to {"dtype", "shape", "data_offsets": [begin, end]} (offsets relative to
// the buffer), plus an optional "__metadata__" object of string -> string.
//
// The reader accepts exactly the files the reference implementation accepts and applies every one
// of its rejection rules, each with its own message that names the file (`source`) and the tensor:
// file shorter than the 8-byte prefix, header larger than 100 MB or than the file, header not
// valid UTF-8, not starting with '{', not valid JSON, unknown dtype, a tensor entry with a missing,
// unknown, repeated or wrongly typed field, a shape or offset entry that is not a non-negative
// 64-bit integer, reversed offsets, offsets past the end of the buffer (truncated file),
// overlapping tensors, holes in the buffer, buffer bytes after the last tensor, element count x
// dtype size != byte range (overflow-checked: an overflow is its own error), duplicate names,
// duplicate metadata keys, a "__metadata__" that is not an object of strings. docs/model_format.md
// lists the messages. Values are not checked here (NaN is legal in the format); the model loader
// refuses non-finite weights.
//
// Memory: parsing allocates O(header size); nothing is allocated from a size the file declares
// before that size has been checked against the file's real size.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace seegrasp::nn::safetensors {

// The reference implementation's dtypes. F8_* are accepted in headers (the reference does) but
// cannot be read as float32 here.
enum class DType {
  Bool,
  U8,
  I8,
  I16,
  U16,
  F16,
  Bf16,
  I32,
  U32,
  F32,
  F64,
  I64,
  U64,
  F8E5M2,
  F8E4M3
};

std::string_view dtype_name(DType dtype);  // "F32", ...
std::size_t dtype_size(DType dtype);       // bytes per element

struct TensorInfo {
  std::string name;
  DType dtype = DType::F32;
  std::vector<std::uint64_t> shape;  // row-major (PyTorch) order; [] is a scalar (1 element)
  std::uint64_t begin = 0;           // byte offset into the buffer
  std::uint64_t end = 0;             // one past the last byte
  // Product of `shape` (1 for a scalar). Never overflows for a TensorInfo from parse_header();
  // throws FormatError naming the tensor if a hand-made shape overflows 64 bits.
  std::uint64_t element_count() const;
};

struct Header {
  std::map<std::string, std::string> metadata;
  std::vector<TensorInfo> tensors;                      // sorted by (begin, end), ties by name
  const TensorInfo* find(std::string_view name) const;  // nullptr if absent
};

// The metadata key under which our writer records each tensor's CRC-32C (core/crc32c.hpp) over
// its stored bytes: a JSON object {"<tensor>": "<8 hex digits>", ...}. Reader::open takes it out
// of metadata() and read_f32 verifies every tensor it reads against it.
inline constexpr std::string_view kChecksumKey = "seegrasp.crc32c";

// Limits applied before any large allocation.
inline constexpr std::uint64_t kMaxHeaderBytes = 100'000'000;  // the reference's limit
inline constexpr std::uint64_t kPrefixBytes = 8;               // the u64 header length

// Validates a header's JSON against a buffer of `buffer_bytes`. `source` names the file in
// messages. Throws FormatError. Pure and allocation-bounded: the entry point for fuzzing.
Header parse_header(std::string_view json, std::uint64_t buffer_bytes, std::string_view source);

// Validates a complete in-memory file (prefix + header + buffer). Throws FormatError.
Header parse(std::span<const std::byte> file, std::string_view source);

// A file opened for reading: only the 8-byte prefix and the header are read and validated at
// open (the declared buffer is checked against the file's size on disk); tensor data is read on
// demand, so a 400 MB model never sits in memory twice. The file stays open (shared between
// copies of the Reader), so replacing the file by an atomic rename after open() does not mix two
// files. Thread-safe: read_f32 may be called from several threads at once.
class Reader {
 public:
  // Throws FileError (cannot open/read) or FormatError (malformed), naming `path`.
  static Reader open(const std::filesystem::path& path);

  const std::filesystem::path& path() const { return path_; }
  const Header& header() const { return header_; }
  const std::map<std::string, std::string>& metadata() const { return header_.metadata; }
  // Whether the file carries kChecksumKey (every file our writer makes does; older files and
  // other writers' do not: their tensors are read unverified).
  bool has_checksums() const { return !checksums_.empty(); }

  // Reads a tensor converted to float32 (F32, F16, BF16 and F64 are converted exactly, F64 rounded
  // to nearest; other dtypes throw FormatError). `out.size()` must equal the element count (else
  // FormatError). `tensor` must come from this reader's header(). With checksums, a tensor whose
  // bytes do not match its CRC-32C is a FormatError naming it. Throws FileError on a read
  // failure or a file that shrank since open(), FileError on a default-constructed Reader.
  void read_f32(const TensorInfo& tensor, std::span<float> out) const;
  std::vector<float> read_f32(std::string_view name) const;  // FormatError if absent

 private:
  struct OpenFile;  // the file descriptor, closed when the last copy of the Reader goes

  std::filesystem::path path_;
  Header header_;
  std::uint64_t buffer_start_ = 0;  // file offset of the byte buffer
  std::uint64_t buffer_bytes_ = 0;  // size of the byte buffer
  std::shared_ptr<const OpenFile> file_;
  std::map<std::string, std::uint32_t, std::less<>> checksums_;  // kChecksumKey, by tensor
};

// One tensor to write, float32 data in row-major (PyTorch) order.
struct TensorToWrite {
  std::string name;
  std::vector<std::uint64_t> shape;
  std::span<const float> data;
  DType dtype = DType::F32;  // F32 or BF16 (rounded to nearest even; NaN stays NaN)
};

// Serialises tensors (in the given order, contiguous from offset 0) and metadata plus every
// tensor's CRC-32C under kChecksumKey (a kChecksumKey in `metadata` is replaced) into
// safetensors bytes; the JSON header is padded with spaces to a multiple of 8 bytes,
// as the reference writer does. Throws ConfigError on duplicate names, a tensor named
// "__metadata__", names or metadata that are not valid UTF-8, a dtype other than F32/BF16, or
// data whose size does not match its shape.
std::string serialize(std::span<const TensorToWrite> tensors,
                      const std::map<std::string, std::string>& metadata);

// The same bytes as serialize(), streamed to a temporary file and renamed onto `path`
// (core/atomic_file.hpp). Throws ConfigError as serialize() (before creating any file) and
// FileError naming `path`.
void write(const std::filesystem::path& path, std::span<const TensorToWrite> tensors,
           const std::map<std::string, std::string>& metadata);

}  // namespace seegrasp::nn::safetensors
