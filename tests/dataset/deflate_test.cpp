// The module's own zlib wrapper: its Adler-32 equals zlib's, its streams are what zlib itself
// writes and reads, and damaged streams are reported, never over-run.
#include "deflate.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <vector>

#include "seegrasp/core/rng.hpp"

namespace seegrasp::dataset::detail {
namespace {

std::vector<std::uint8_t> random_bytes(std::size_t n, std::uint64_t seed, int levels = 256) {
  Rng rng(seed);
  std::vector<std::uint8_t> out(n);
  for (auto& b : out) b = static_cast<std::uint8_t>(rng.below(static_cast<std::uint64_t>(levels)));
  return out;
}

TEST(DatasetDeflate, Adler32MatchesZlibForEveryLengthAndStart) {
  const std::vector<std::uint8_t> data = random_bytes(300000, 1);
  std::vector<std::uint8_t> ones(70000, 255);  // worst case for lane overflow
  for (std::size_t n = 0; n < 2100; ++n) {
    ASSERT_EQ(adler32_of(data.data(), n), adler32(1, data.data(), static_cast<uInt>(n))) << n;
  }
  for (const std::size_t n : {5535u, 5536u, 5537u, 5552u, 11104u, 65536u, 150528u, 300000u}) {
    EXPECT_EQ(adler32_of(data.data(), n), adler32(1, data.data(), static_cast<uInt>(n))) << n;
    EXPECT_EQ(adler32_of(data.data(), n, 0xfff0fff0u % 65521u),
              adler32(0xfff0fff0u % 65521u, data.data(), static_cast<uInt>(n)))
        << n;
  }
  EXPECT_EQ(adler32_of(ones.data(), ones.size()),
            adler32(1, ones.data(), static_cast<uInt>(ones.size())));
  const uLong start = adler32(1, ones.data(), 1000);
  EXPECT_EQ(adler32_of(ones.data() + 1000, 60000, static_cast<std::uint32_t>(start)),
            adler32(start, ones.data() + 1000, 60000));
}

TEST(DatasetDeflate, WritesWhatZlibWritesAndReadsBack) {
  for (const int level : {0, 1, 6, 9}) {
    for (const bool rle : {true, false}) {
      const std::vector<std::uint8_t> data = random_bytes(20000, 7, 3);  // compressible
      std::vector<std::uint8_t> ours = {0xAA};  // appends after what is there
      deflate_append(data.data(), data.size(), level, rle, ours);
      ASSERT_EQ(ours[0], 0xAA);
      ours.erase(ours.begin());
      // zlib's own wrapper around the same settings gives the same bytes.
      z_stream z{};
      ASSERT_EQ(deflateInit2(&z, level, Z_DEFLATED, 15, 8, rle ? Z_RLE : Z_DEFAULT_STRATEGY), Z_OK);
      std::vector<std::uint8_t> theirs(deflateBound(&z, data.size()));
      z.next_in = const_cast<Bytef*>(data.data());
      z.avail_in = static_cast<uInt>(data.size());
      z.next_out = theirs.data();
      z.avail_out = static_cast<uInt>(theirs.size());
      ASSERT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
      theirs.resize(z.total_out);
      deflateEnd(&z);
      EXPECT_EQ(ours, theirs) << "level " << level << " rle " << rle;

      std::vector<std::uint8_t> back(data.size());
      EXPECT_EQ(inflate_exact(ours.data(), ours.size(), back.data(), back.size()), "");
      EXPECT_EQ(back, data);
      uLongf n = static_cast<uLongf>(back.size());
      EXPECT_EQ(uncompress(back.data(), &n, ours.data(), static_cast<uLong>(ours.size())), Z_OK);
    }
  }
}

TEST(DatasetDeflate, ReportsDamagedStreams) {
  const std::vector<std::uint8_t> data = random_bytes(5000, 3, 4);
  std::vector<std::uint8_t> stream;
  deflate_append(data.data(), data.size(), 1, true, stream);
  std::vector<std::uint8_t> out(data.size());
  const auto inflate = [&](std::vector<std::uint8_t> s, std::size_t size) {
    std::vector<std::uint8_t> dst(size + 16, 0x5A);
    const std::string why = inflate_exact(s.data(), s.size(), dst.data(), size);
    for (std::size_t i = size; i < dst.size(); ++i) EXPECT_EQ(dst[i], 0x5A) << "wrote past the end";
    return why;
  };
  EXPECT_EQ(inflate(stream, data.size()), "");
  auto bad = stream;
  bad[0] ^= 0x01;
  EXPECT_NE(inflate(bad, data.size()).find("header"), std::string::npos);
  bad = stream;
  bad.back() ^= 0x01;  // the Adler-32 trailer
  EXPECT_EQ(inflate(bad, data.size()), "zlib: incorrect data check");
  bad = stream;
  bad.resize(bad.size() - 2);
  EXPECT_NE(inflate(bad, data.size()), "");
  bad = stream;
  bad.resize(bad.size() / 2);
  EXPECT_NE(inflate(bad, data.size()).find("ends early"), std::string::npos);
  EXPECT_NE(inflate(stream, data.size() - 1).find("more than"), std::string::npos);
  EXPECT_NE(inflate(stream, data.size() + 1), "");
  // Random damage in the body: the same verdict and data as zlib's own uncompress(). (Not
  // "always an error": Adler-32 is weak, and two of these flips decode to other data with the
  // same checksum, which zlib and HDF5 accept too.)
  int errors = 0;
  for (int k = 0; k < 200; ++k) {
    bad = stream;
    bad[2 + static_cast<std::size_t>(k * 7919) % (stream.size() - 6)] ^=
        static_cast<std::uint8_t>(1 + k % 255);
    std::vector<std::uint8_t> dst(data.size());
    const std::string why = inflate_exact(bad.data(), bad.size(), dst.data(), dst.size());
    std::vector<std::uint8_t> reference(data.size());
    uLongf n = static_cast<uLongf>(reference.size());
    const int rc = uncompress(reference.data(), &n, bad.data(), static_cast<uLong>(bad.size()));
    const bool zlib_accepts = rc == Z_OK && n == reference.size();
    EXPECT_EQ(why.empty(), zlib_accepts) << k << ": " << why;
    if (why.empty()) {
      EXPECT_EQ(dst, reference) << k;
    } else {
      ++errors;
    }
  }
  EXPECT_GE(errors, 190);
}

}  // namespace
}  // namespace seegrasp::dataset::detail
