#pragma once
// Internal: raw chunks, read past HDF5's filter pipeline and undone here, so that a corrupt chunk
// is named (its dataset, its index, its offset) and decompression runs outside the HDF5 lock.
// Every function that takes an hid_t needs the HDF5 lock held (hdf5.hpp).
#include <cstdint>
#include <string>
#include <vector>

#include "dataset_checker.hpp"
#include "hdf5.hpp"

namespace seegrasp::dataset::detail {

// Reads the stored bytes of the chunk at `offset` of `ds` into `raw`, and its filter mask (bit i
// set: filter i of the pipeline was skipped for this chunk). A stored size of 0 or above `limit`
// is a damaged index, refused before allocating for it. `what` prefixes the messages.
void read_raw_chunk(hid_t ds, const hsize_t* offset, std::uint64_t limit,
                    std::vector<std::uint8_t>& raw, std::uint32_t& filter_mask, const Where& where,
                    const std::string& what);

// Undoes the filters of one raw chunk of a dataset with Storage::own_filters: verifies its
// Fletcher-32 checksum (Storage::fletcher32), then inflates it (Storage::deflate) or copies it,
// into exactly `size` bytes at `out`. Needs no lock. Returns an empty string, or why the chunk is
// corrupt ("its Fletcher-32 checksum is 0x... but its bytes sum to 0x...", "corrupt compressed
// data (...)", "... bytes, expected ...").
std::string decode_chunk(const Storage& storage, std::uint32_t filter_mask,
                         const std::vector<std::uint8_t>& raw, std::uint8_t* out, std::size_t size);

// Whether the last filter of a dataset creation property list is Fletcher-32.
bool last_filter_is_fletcher32(hid_t dcpl);

// For a dataset whose last filter is Fletcher-32: the first chunk whose stored checksum does not
// match its bytes, as "chunk 3 of 10 at (3, 0, 0, 0): its Fletcher-32 checksum ...", or an empty
// string if every chunk matches (or the dataset has no such checksum). For naming the chunk after
// HDF5 refused to read a dataset.
std::string find_checksum_mismatch(hid_t ds);

// H5Dread of the whole dataset into `buffer` as `mem_type`; on failure throws FormatError naming
// the chunk whose checksum failed if there is one (find_checksum_mismatch), else HDF5's reason.
void read_whole(hid_t ds, hid_t mem_type, void* buffer, const Where& where,
                const std::string& what);

}  // namespace seegrasp::dataset::detail
