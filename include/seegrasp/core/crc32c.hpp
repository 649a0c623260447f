#pragma once
// CRC-32C (Castagnoli, the iSCSI/ext4 polynomial 0x1EDC6F41, reflected), the checksum model files
// carry per tensor. Uses the SSE4.2 crc32 instruction where the CPU has it (about 20 GB/s on one
// core here), a table elsewhere; both give the same value.
#include <cstddef>
#include <cstdint>

namespace seegrasp {

// Continues `crc` (0 to start) over `size` bytes at `data`: crc32c(crc32c(0, a), b) is the CRC of
// a followed by b. crc32c(0, "123456789", 9) == 0xE3069283.
std::uint32_t crc32c(std::uint32_t crc, const void* data, std::size_t size) noexcept;

}  // namespace seegrasp
