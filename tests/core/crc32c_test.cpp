#include "seegrasp/core/crc32c.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "seegrasp/core/rng.hpp"

namespace seegrasp {
namespace {

// The bit-at-a-time definition, the reference for both implementations.
std::uint32_t reference(const std::string& bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (const unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
  }
  return ~c;
}

TEST(Crc32c, MatchesTheStandardCheckValue) {
  EXPECT_EQ(crc32c(0, "123456789", 9), 0xE3069283u);  // RFC 3720's CRC-32C check value
  EXPECT_EQ(crc32c(0, "", 0), 0u);
}

TEST(Crc32c, MatchesTheBitwiseDefinitionAtEveryLengthAndContinues) {
  Rng rng(5);
  std::string bytes;
  for (int n = 0; n < 300; ++n) {
    EXPECT_EQ(crc32c(0, bytes.data(), bytes.size()), reference(bytes)) << n << " bytes";
    bytes.push_back(static_cast<char>(rng.below(256)));
  }
  const std::uint32_t whole = crc32c(0, bytes.data(), bytes.size());
  for (const std::size_t cut : {std::size_t{1}, std::size_t{7}, std::size_t{8}, std::size_t{150}}) {
    EXPECT_EQ(crc32c(crc32c(0, bytes.data(), cut), bytes.data() + cut, bytes.size() - cut), whole);
  }
}

TEST(Crc32c, ChangesWithAnySingleBit) {
  std::vector<unsigned char> data(4096, 0x5A);
  const std::uint32_t clean = crc32c(0, data.data(), data.size());
  for (std::size_t bit = 0; bit < data.size() * 8; bit += 97) {
    data[bit / 8] ^= static_cast<unsigned char>(1u << (bit % 8));
    EXPECT_NE(crc32c(0, data.data(), data.size()), clean) << "bit " << bit;
    data[bit / 8] ^= static_cast<unsigned char>(1u << (bit % 8));
  }
}

}  // namespace
}  // namespace seegrasp
