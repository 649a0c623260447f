// Reading tensors from a safetensors file (pread, chunked dtype conversion) and writing one
// atomically. The header's parsing is safetensors_header.cpp's.
#include "seegrasp/nn/safetensors.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "safetensors_format.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/crc32c.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/untrusted_text.hpp"
#include "seegrasp/nn/half.hpp"

// The format is little-endian; tensors are copied byte for byte into host floats.
static_assert(std::endian::native == std::endian::little, "safetensors I/O assumes little-endian");
static_assert(std::numeric_limits<float>::is_iec559 && std::numeric_limits<double>::is_iec559);

namespace seegrasp::nn::safetensors {

using namespace detail;

namespace {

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
// The CRC-32C of a tensor's bytes as emit() writes them.
std::uint32_t stored_crc(const TensorToWrite& tensor) {
  if (tensor.dtype == DType::F32) return crc32c(0, tensor.data.data(), tensor.data.size_bytes());
  std::uint32_t crc = 0;
  std::vector<std::uint16_t> chunk;
  constexpr std::size_t kChunk = 1 << 16;
  for (std::size_t start = 0; start < tensor.data.size(); start += kChunk) {
    const std::size_t count = std::min(kChunk, tensor.data.size() - start);
    chunk.resize(count);
    for (std::size_t i = 0; i < count; ++i) chunk[i] = f32_to_bf16(tensor.data[start + i]);
    crc = crc32c(crc, chunk.data(), count * 2);
  }
  return crc;
}

std::string hex8(std::uint32_t v) {
  char text[9];
  std::snprintf(text, sizeof text, "%08x", v);
  return text;
}

// {"<tensor>": "<crc>", ...} for kChecksumKey, in the tensors' order.
std::string checksum_json(std::span<const TensorToWrite> tensors) {
  nlohmann::ordered_json sums = nlohmann::ordered_json::object();
  for (const auto& tensor : tensors) sums[tensor.name] = hex8(stored_crc(tensor));
  return sums.dump();
}

std::string make_header(std::span<const TensorToWrite> tensors,
                        const std::map<std::string, std::string>& caller_metadata) {
  // The tensors first: their names must be valid before the checksums are keyed by them.
  nlohmann::ordered_json entries = nlohmann::ordered_json::object();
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
    auto& entry = entries[tensor.name] = nlohmann::ordered_json::object();
    entry["dtype"] = dtype_name(tensor.dtype);
    entry["shape"] = tensor.shape;
    entry["data_offsets"] = nlohmann::ordered_json::array({offset, offset + bytes});
    offset += bytes;
  }
  std::map<std::string, std::string> metadata = caller_metadata;
  metadata[std::string(kChecksumKey)] = checksum_json(tensors);
  nlohmann::ordered_json root = nlohmann::ordered_json::object();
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
  for (auto& [name, entry] : entries.items()) root[name] = std::move(entry);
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

// Takes kChecksumKey out of the metadata: one 8-hex-digit CRC for each tensor, no more, no less.
std::map<std::string, std::uint32_t, std::less<>> take_checksums(Header& header,
                                                                std::string_view source) {
  std::map<std::string, std::uint32_t, std::less<>> sums;
  const auto it = header.metadata.find(std::string(kChecksumKey));
  if (it == header.metadata.end()) return sums;
  const std::string where = "metadata " + std::string(kChecksumKey);
  check_json_nesting(it->second, std::string(source) + ": " + where, 2);
  const auto json = nlohmann::json::parse(it->second, nullptr, /*allow_exceptions=*/false);
  if (!json.is_object()) fail(source, where + " is not a JSON object of tensor checksums");
  for (const auto& [name, value] : json.items()) {
    const std::string text = value.is_string() ? value.get<std::string>() : std::string();
    std::uint32_t crc = 0;
    const bool hex = text.size() == 8 && text.find_first_not_of("0123456789abcdef") == text.npos;
    if (!hex || header.find(name) == nullptr) {
      fail(source, where + ": entry " + shown(name) +
                       (hex ? " names no tensor of the file" : " is not 8 hex digits"));
    }
    crc = static_cast<std::uint32_t>(std::stoul(text, nullptr, 16));
    sums.emplace(name, crc);
  }
  for (const TensorInfo& t : header.tensors) {
    if (sums.find(t.name) == sums.end()) fail(source, where + " has no entry for " + tensor_label(t.name));
  }
  header.metadata.erase(it);
  return sums;
}

}  // namespace

Reader Reader::open(const std::filesystem::path& path) {
  const std::string source = path.string();
  regular_file_size(path);  // a FIFO would block the open below forever
  // O_NONBLOCK as well: should a FIFO replace the file after the check, open() still returns.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw FileError(source + ": cannot open: " + errno_text());
  auto file = std::make_shared<const OpenFile>(fd);

  struct stat info {};
  if (::fstat(fd, &info) != 0) throw FileError(source + ": cannot stat: " + errno_text());
  if (!S_ISREG(info.st_mode)) throw FileError(source + ": not a regular file: refused");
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
  reader.checksums_ = take_checksums(reader.header_, source);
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
  std::uint32_t crc = 0;
  if (tensor.dtype == DType::F32) {
    read_or_fail(tensor.begin, out.data(), out.size_bytes());
    if (!checksums_.empty()) crc = crc32c(0, out.data(), out.size_bytes());
  } else {
    constexpr std::size_t kChunkElements = 1 << 15;
    std::vector<unsigned char> chunk(std::min<std::uint64_t>(count, kChunkElements) *
                                     element_bytes);
    for (std::size_t start = 0; start < count; start += kChunkElements) {
      const std::size_t n = std::min<std::size_t>(kChunkElements, count - start);
      read_or_fail(tensor.begin + start * element_bytes, chunk.data(), n * element_bytes);
      if (!checksums_.empty()) crc = crc32c(crc, chunk.data(), n * element_bytes);
      convert_to_f32(tensor.dtype, chunk.data(), n, out.data() + start);
    }
  }
  if (checksums_.empty()) return;
  const auto expected = checksums_.find(tensor.name);
  if (expected != checksums_.end() && expected->second != crc) {
    fail(source, label + ": its bytes have CRC-32C " + hex8(crc) + ", the file records " +
                     hex8(expected->second) +
                     ": the weights changed after they were written (a damaged or edited "
                     "file): refused");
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
