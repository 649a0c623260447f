#include "fletcher32.hpp"

namespace seegrasp::dataset::detail {

std::uint32_t fletcher32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t sum1 = 0, sum2 = 0;
  std::size_t words = size / 2;
  // Folded every 360 words, as libhdf5 does: the fold points change which of 0 and 65535 a sum
  // that is 0 modulo 65535 ends as, so they are part of the checksum's definition.
  while (words > 0) {
    const std::size_t block = words < 360 ? words : 360;
    words -= block;
    for (std::size_t i = 0; i < block; ++i, data += 2) {
      sum1 += (static_cast<std::uint32_t>(data[0]) << 8) | data[1];
      sum2 += sum1;
    }
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  if (size % 2 != 0) {
    sum1 += static_cast<std::uint32_t>(data[0]) << 8;
    sum2 += sum1;
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  sum1 = (sum1 & 0xffff) + (sum1 >> 16);
  sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  return (sum2 << 16) | sum1;
}

void append_fletcher32(std::vector<std::uint8_t>& chunk) {
  const std::uint32_t sum = fletcher32(chunk.data(), chunk.size());
  for (int i = 0; i < 4; ++i) chunk.push_back(static_cast<std::uint8_t>(sum >> (8 * i)));
}

StoredChecksum check_fletcher32(const std::uint8_t* chunk, std::size_t size) {
  StoredChecksum c;
  if (size < 4) {
    c.computed = ~0u;  // nothing stored: never a match
    return c;
  }
  const std::uint8_t* tail = chunk + size - 4;
  c.stored = static_cast<std::uint32_t>(tail[0]) | (static_cast<std::uint32_t>(tail[1]) << 8) |
             (static_cast<std::uint32_t>(tail[2]) << 16) |
             (static_cast<std::uint32_t>(tail[3]) << 24);
  c.computed = fletcher32(chunk, size - 4);
  return c;
}

}  // namespace seegrasp::dataset::detail
