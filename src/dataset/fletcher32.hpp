#pragma once
// Internal: HDF5's Fletcher-32 checksum filter (H5Z_FILTER_FLETCHER32), as the reader and writer
// handle chunks themselves. The filter appends to a chunk's (already compressed) bytes a 32-bit
// checksum of them, stored little-endian; HDF5 verifies it when it reads the chunk through its
// filter pipeline, and so does the reader for the chunks it reads raw (H5Dread_chunk).
//
// The sum is Fletcher's over 16-bit words taken big-endian (byte 2k is the high byte), both
// running sums folded modulo 65535 (as end-around carries); an odd last byte counts as a word
// whose low byte is 0. The result is (sum2 << 16) | sum1. tests/dataset/fletcher32_test.cpp
// checks it against chunks libhdf5's own filter wrote.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace seegrasp::dataset::detail {

std::uint32_t fletcher32(const std::uint8_t* data, std::size_t size);

// Appends the checksum of `chunk`'s bytes to it (what the filter stores).
void append_fletcher32(std::vector<std::uint8_t>& chunk);

// The checksum stored in the last 4 bytes of a filtered chunk of `size` >= 4 bytes, and the one
// its other bytes have.
struct StoredChecksum {
  std::uint32_t stored = 0;
  std::uint32_t computed = 0;
  bool matches() const { return stored == computed; }
};
StoredChecksum check_fletcher32(const std::uint8_t* chunk, std::size_t size);

}  // namespace seegrasp::dataset::detail
