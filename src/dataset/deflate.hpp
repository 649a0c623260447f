#pragma once
// Internal: zlib-format deflate streams, exactly what HDF5's deflate filter (H5Z_FILTER_DEFLATE)
// stores and reads, so chunks compressed here are a standard gzip-filtered HDF5 dataset that
// h5py opens with no plugin. Both functions are thread-safe (per-thread zlib state).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace seegrasp::dataset::detail {

// Appends the zlib stream of src[0, size) to `out`. `level` 0..9; `run_length` selects Z_RLE.
// Throws std::bad_alloc or Error if zlib fails (it does not on valid arguments).
void deflate_append(const std::uint8_t* src, std::size_t size, int level, bool run_length,
                    std::vector<std::uint8_t>& out);

// Adler-32 of data[0, size) continuing from `adler` (1 to start), as zlib's adler32() computes
// it; vectorised with AVX2 where the CPU has it.
std::uint32_t adler32_of(const std::uint8_t* data, std::size_t size, std::uint32_t adler = 1);

// Inflates a zlib stream that must decode to exactly `dst_size` bytes (Adler-32 checked).
// Returns an empty string on success, otherwise what is wrong ("zlib: incorrect data check",
// "decodes to more than 3072 bytes", ...). Never writes past dst[dst_size).
std::string inflate_exact(const std::uint8_t* src, std::size_t src_size, std::uint8_t* dst,
                          std::size_t dst_size);

}  // namespace seegrasp::dataset::detail
