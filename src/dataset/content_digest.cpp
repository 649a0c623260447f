// Reader::content_digest(): a fingerprint of every stored byte of a dataset's data that reads
// only what the file already holds about them. Each chunk that carries a Fletcher-32 checksum
// (every chunk seegrasp writes) contributes its stored checksum, its size and its place: 4 bytes
// read per chunk instead of the chunk, and nothing decompressed. Datasets without checksums
// contribute their raw stored bytes. A changed image, label, state or mask changes the digest
// (up to Fletcher-32's own blind spots and 64-bit collisions: a guard against a different file,
// not against an adversary who edits checksums too).
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

#include "chunk_filters.hpp"
#include "reader_impl.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::dataset {
using detail::check_id;
using detail::check_rc;
using detail::Fault;
using detail::Hid;
using detail::Where;

namespace {

struct Fnv64 {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  void add(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      h ^= p[i];
      h *= 0x100000001b3ULL;
    }
  }
  template <typename T>
  void add_value(const T& v) {
    add(&v, sizeof v);
  }
};

// A descriptor on the file for the 4-byte reads, closed at the end; -1 for a file image.
class RawFile {
 public:
  explicit RawFile(const std::filesystem::path* path)
      : fd_(path ? ::open(path->c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK) : -1) {}
  ~RawFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawFile(const RawFile&) = delete;
  RawFile& operator=(const RawFile&) = delete;
  // The 4 bytes at `offset`; false if they cannot be read.
  bool read4(haddr_t offset, unsigned char out[4]) const {
    return fd_ >= 0 && ::pread(fd_, out, 4, static_cast<off_t>(offset)) == 4;
  }

 private:
  int fd_;
};

// Variable-length strings (h5py writes masks' demo names so): their characters, each with its
// length. The stored bytes are heap references, and reading them allocates; both are released.
void digest_strings(hid_t ds, hid_t space, std::size_t n, const Where& w, Fnv64& f) {
  Hid text(check_id(H5Tcopy(H5T_C_S1), Fault::Format, w, "cannot make a string type"));
  check_rc(H5Tset_size(text.get(), H5T_VARIABLE), Fault::Format, w, "cannot make a string type");
  std::vector<char*> strings(n, nullptr);
  if (n == 0) return;
  check_rc(H5Dread(ds, text.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, strings.data()), Fault::Format,
           w, "cannot read");
  for (const char* s : strings) {
    const std::size_t length = s ? std::strlen(s) : 0;
    f.add_value(length);
    if (s) f.add(s, length);
  }
  H5Dvlen_reclaim(text.get(), space, H5P_DEFAULT, strings.data());
}

void digest_dataset(hid_t ds, const RawFile& raw, const Where& w, Fnv64& f) {
  Hid dcpl(check_id(H5Dget_create_plist(ds), Fault::Format, w, "cannot read the layout"));
  if (H5Pget_layout(dcpl.get()) != H5D_CHUNKED) {
    // Small (compact or contiguous): its bytes, as stored.
    Hid type(check_id(H5Dget_type(ds), Fault::Format, w, "cannot read the dtype"));
    Hid space(check_id(H5Dget_space(ds), Fault::Format, w, "cannot read the shape"));
    const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get()));
    if (H5Tis_variable_str(type.get()) > 0) {
      digest_strings(ds, space.get(), n, w, f);
      return;
    }
    std::vector<unsigned char> bytes(n * H5Tget_size(type.get()));
    if (!bytes.empty()) {
      check_rc(H5Dread(ds, type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()),
               Fault::Format, w, "cannot read");
    }
    f.add(bytes.data(), bytes.size());
    return;
  }
  const bool checksummed = detail::last_filter_is_fletcher32(dcpl.get());
  Hid space(check_id(H5Dget_space(ds), Fault::Format, w, "cannot read the shape"));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t chunks = 0;
  check_rc(H5Dget_num_chunks(ds, space.get(), &chunks), Fault::Format, w, "cannot count chunks");
  std::vector<hsize_t> offset(static_cast<std::size_t>(std::max(rank, 1)));
  std::vector<std::uint8_t> bytes;
  for (hsize_t i = 0; i < chunks; ++i) {
    unsigned filter_mask = 0;
    haddr_t address = HADDR_UNDEF;
    hsize_t size = 0;
    check_rc(H5Dget_chunk_info(ds, space.get(), i, offset.data(), &filter_mask, &address, &size),
             Fault::Format, w, "cannot locate chunk " + std::to_string(i));
    f.add(offset.data(), offset.size() * sizeof(hsize_t));
    f.add_value(size);
    unsigned char sum[4];
    if (checksummed && size >= 4 && filter_mask == 0 && raw.read4(address + size - 4, sum)) {
      f.add(sum, 4);
      continue;
    }
    std::uint32_t mask = 0;
    detail::read_raw_chunk(ds, offset.data(), size, bytes, mask, w, "chunk " + std::to_string(i));
    f.add(bytes.data(), bytes.size());
  }
}

}  // namespace

std::string Reader::content_digest() const {
  const Impl& m = *impl_;
  const RawFile raw(m.path.empty() ? nullptr : &m.path);
  Fnv64 f;
  auto lock = detail::lock_hdf5();
  const auto add = [&](const std::string& object) {
    const Where w = m.where(object);
    Hid ds(check_id(H5Dopen2(m.file.get(), object.c_str(), H5P_DEFAULT), Fault::Format, w,
                    "cannot open"));
    f.add(object.data(), object.size());
    digest_dataset(ds.get(), raw, w, f);
  };
  for (const detail::DemoEntry& d : m.demos) {
    for (const std::string_view relative :
         {kCurrentImage, kTargetImage, kActions, kJointPositions, kTcpPose, kCameraPose,
          kBallPosition, kCommand, kTime}) {
      add(d.group_path + "/" + std::string(relative));
    }
    if (m.yaw_rate_limit > 0.0) add(d.group_path + "/" + std::string(kYawActions));
  }
  for (const auto& split : m.splits) add("/mask/" + split.first);
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(f.h));
  return text;
}

}  // namespace seegrasp::dataset
