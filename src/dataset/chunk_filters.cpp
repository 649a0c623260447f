#include "chunk_filters.hpp"

#include <cstdio>
#include <cstring>

#include "deflate.hpp"
#include "fletcher32.hpp"

namespace seegrasp::dataset::detail {
namespace {

std::string hex32(std::uint32_t v) {
  char text[11];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

std::string checksum_mismatch(const StoredChecksum& c) {
  return "its Fletcher-32 checksum is " + hex32(c.stored) + " but its bytes sum to " +
         hex32(c.computed) + " (the file is damaged)";
}

}  // namespace

void read_raw_chunk(hid_t ds, const hsize_t* offset, std::uint64_t limit,
                    std::vector<std::uint8_t>& raw, std::uint32_t& filter_mask, const Where& where,
                    const std::string& what) {
  hsize_t stored = 0;
  check_rc(H5Dget_chunk_storage_size(ds, offset, &stored), Fault::Format, where,
           what + ": cannot locate its chunk");
  if (stored == 0 || stored > limit) {
    throw_format(where, what + ": its chunk claims " + std::to_string(stored) +
                            " stored bytes, at most " + std::to_string(limit) +
                            " expected (damaged file)");
  }
  raw.resize(static_cast<std::size_t>(stored));
  filter_mask = 0;
  check_rc(H5Dread_chunk(ds, H5P_DEFAULT, offset, &filter_mask, raw.data()), Fault::Format, where,
           what + ": cannot read its chunk");
}

std::string decode_chunk(const Storage& storage, std::uint32_t filter_mask,
                         const std::vector<std::uint8_t>& raw, std::uint8_t* out,
                         std::size_t size) {
  std::size_t payload = raw.size();
  // The pipeline is [deflate,] [fletcher32]: Fletcher-32 is filter 1 after deflate, else 0.
  const unsigned checksum_bit = storage.deflate ? 1u : 0u;
  if (storage.fletcher32 && (filter_mask & (1u << checksum_bit)) == 0) {
    const StoredChecksum c = check_fletcher32(raw.data(), raw.size());
    if (!c.matches()) return checksum_mismatch(c);
    payload -= 4;
  }
  if (storage.deflate && (filter_mask & 1u) == 0) {
    const std::string why = inflate_exact(raw.data(), payload, out, size);
    return why.empty() ? why : "corrupt compressed data (" + why + ")";
  }
  if (payload != size) {
    return "uncompressed chunk of " + std::to_string(payload) + " bytes, expected " +
           std::to_string(size);
  }
  std::memcpy(out, raw.data(), size);
  return {};
}

bool last_filter_is_fletcher32(hid_t dcpl) {
  if (H5Pget_layout(dcpl) != H5D_CHUNKED) return false;
  const int filters = H5Pget_nfilters(dcpl);
  if (filters < 1) return false;
  unsigned flags = 0;
  std::size_t cd_count = 0;
  return H5Pget_filter2(dcpl, static_cast<unsigned>(filters - 1), &flags, &cd_count, nullptr, 0,
                        nullptr, nullptr) == H5Z_FILTER_FLETCHER32;
}

std::string find_checksum_mismatch(hid_t ds) {
  Hid dcpl(H5Dget_create_plist(ds));
  if (!dcpl || !last_filter_is_fletcher32(dcpl.get())) {
    H5Eclear2(H5E_DEFAULT);
    return {};
  }
  const unsigned checksum_bit = static_cast<unsigned>(H5Pget_nfilters(dcpl.get()) - 1);
  Hid space(H5Dget_space(ds));
  if (!space) return {};
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t chunks = 0;
  if (rank < 1 || H5Dget_num_chunks(ds, space.get(), &chunks) < 0) return {};
  std::vector<hsize_t> offset(static_cast<std::size_t>(rank));
  std::vector<std::uint8_t> raw;
  for (hsize_t i = 0; i < chunks; ++i) {
    unsigned mask = 0;
    haddr_t address = 0;
    hsize_t size = 0;
    if (H5Dget_chunk_info(ds, space.get(), i, offset.data(), &mask, &address, &size) < 0) break;
    // The reader has bounded chunk sizes at open; a size beyond 1 GB is a damaged index here.
    if (size == 0 || size > (hsize_t{1} << 30) || (mask & (1u << checksum_bit)) != 0) continue;
    raw.resize(static_cast<std::size_t>(size));
    std::uint32_t read_mask = 0;
    if (H5Dread_chunk(ds, H5P_DEFAULT, offset.data(), &read_mask, raw.data()) < 0) break;
    const StoredChecksum c = check_fletcher32(raw.data(), raw.size());
    if (!c.matches()) {
      H5Eclear2(H5E_DEFAULT);
      return "chunk " + std::to_string(i) + " of " + std::to_string(chunks) + " at " +
             describe_dims(offset) + ": " + checksum_mismatch(c);
    }
  }
  H5Eclear2(H5E_DEFAULT);
  return {};
}

void read_whole(hid_t ds, hid_t mem_type, void* buffer, const Where& where,
                const std::string& what) {
  if (H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer) >= 0) return;
  const std::string hdf5_reason = take_hdf5_errors();
  const std::string mismatch = find_checksum_mismatch(ds);
  if (!mismatch.empty()) throw_format(where, what + ": " + mismatch);
  throw_format(where,
               what + (hdf5_reason.empty() ? std::string() : " (HDF5: " + hdf5_reason + ")"));
}

}  // namespace seegrasp::dataset::detail
