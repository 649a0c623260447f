#include "deflate.hpp"

#include <zlib.h>

#include <algorithm>
#include <limits>

#include "seegrasp/core/error.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define SEEGRASP_ADLER32_AVX2 1
#endif

namespace seegrasp::dataset::detail {
namespace {

// zlib's state costs ~300 KB to set up (window, hash tables); each thread keeps one and resets
// it per chunk, so compressing a 9 KB image does not pay for a fresh allocation every time.
struct DeflateState {
  z_stream stream{};
  int level = -1;
  int strategy = -1;
  bool ready = false;
  ~DeflateState() {
    if (ready) deflateEnd(&stream);
  }
};

struct InflateState {
  z_stream stream{};
  bool ready = false;
  ~InflateState() {
    if (ready) inflateEnd(&stream);
  }
};

// zlib counts in uInt. Chunks are bounded far below that (ReaderOptions::max_chunk_bytes, one
// image per chunk when writing), so one call covers a whole chunk.
constexpr std::size_t kMaxBytes = std::numeric_limits<uInt>::max();
constexpr std::uint32_t kAdlerBase = 65521;

std::string zlib_message(const z_stream& z, const char* fallback) {
  return std::string("zlib: ") + (z.msg != nullptr ? z.msg : fallback);
}

#ifdef SEEGRASP_ADLER32_AVX2
// Adler-32 over 32-byte blocks: s1 gains the byte sums (psadbw), s2 gains 32 x the running s1
// per block plus the bytes weighted 32..1 (pmaddubsw). Runs of at most 173 blocks keep every
// 32-bit lane from overflowing before the modulo.
__attribute__((target("avx2"))) std::uint32_t adler32_avx2(std::uint32_t adler,
                                                           const std::uint8_t* p, std::size_t n) {
  std::uint64_t s1 = adler & 0xffff;
  std::uint64_t s2 = adler >> 16;
  const __m256i weights =
      _mm256_setr_epi8(32, 31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14,
                       13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1);
  const __m256i ones = _mm256_set1_epi16(1);
  const __m256i zero = _mm256_setzero_si256();
  while (n >= 32) {
    const std::size_t blocks = std::min<std::size_t>(n / 32, 173);
    n -= blocks * 32;
    s2 += s1 * 32 * blocks;
    __m256i prefix = zero;  // sum over blocks of the byte sums before each block
    __m256i sums = zero;
    __m256i weighted = zero;
    for (std::size_t b = 0; b < blocks; ++b, p += 32) {
      const __m256i bytes = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
      prefix = _mm256_add_epi32(prefix, sums);
      sums = _mm256_add_epi32(sums, _mm256_sad_epu8(bytes, zero));
      weighted =
          _mm256_add_epi32(weighted, _mm256_madd_epi16(_mm256_maddubs_epi16(bytes, weights), ones));
    }
    // (No helper function: it would not inherit the avx2 target without -march=native.)
    alignas(32) std::uint32_t lanes[3][8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(lanes[0]), sums);
    _mm256_store_si256(reinterpret_cast<__m256i*>(lanes[1]), prefix);
    _mm256_store_si256(reinterpret_cast<__m256i*>(lanes[2]), weighted);
    std::uint64_t total[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      for (const std::uint32_t lane : lanes[k]) total[k] += lane;
    }
    s1 += total[0];
    s2 += 32 * total[1] + total[2];
    s1 %= kAdlerBase;
    s2 %= kAdlerBase;
  }
  for (; n > 0; --n, ++p) {
    s1 += *p;
    s2 += s1;
  }
  return static_cast<std::uint32_t>((s2 % kAdlerBase) << 16 | (s1 % kAdlerBase));
}
#endif

// zlib's header for the stream it would have written itself (RFC 1950: CM 8, a 32 KiB window,
// FLEVEL as zlib derives it from level and strategy, FCHECK).
std::uint16_t zlib_header(int level, int strategy) {
  unsigned level_flags = 0;
  if (strategy >= Z_HUFFMAN_ONLY || level < 2) {
    level_flags = 0;
  } else if (level < 6) {
    level_flags = 1;
  } else if (level == 6) {
    level_flags = 2;
  } else {
    level_flags = 3;
  }
  unsigned header = (0x78u << 8) | (level_flags << 6);
  header += 31 - header % 31;
  return static_cast<std::uint16_t>(header);
}

}  // namespace

std::uint32_t adler32_of(const std::uint8_t* data, std::size_t size, std::uint32_t adler) {
#ifdef SEEGRASP_ADLER32_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return adler32_avx2(adler, data, size);
#endif
  // zlib's own, in steps it can count.
  while (size > 0) {
    const std::size_t step = std::min(size, kMaxBytes);
    adler = static_cast<std::uint32_t>(adler32(adler, data, static_cast<uInt>(step)));
    data += step;
    size -= step;
  }
  return adler;
}

void deflate_append(const std::uint8_t* src, std::size_t size, int level, bool run_length,
                    std::vector<std::uint8_t>& out) {
  if (size > kMaxBytes / 2) {
    throw Error("zlib: chunk of " + std::to_string(size) + " bytes too large");
  }
  thread_local DeflateState state;
  const int strategy = run_length ? Z_RLE : Z_DEFAULT_STRATEGY;
  z_stream& z = state.stream;
  if (!state.ready || state.level != level || state.strategy != strategy) {
    if (state.ready) deflateEnd(&z);
    state.ready = false;
    z = z_stream{};
    // A raw deflate stream (windowBits -15); the zlib wrapper is added here, because zlib's own
    // Adler-32 is a scalar loop that cost a quarter of the compression time.
    if (deflateInit2(&z, level, Z_DEFLATED, -15, 8, strategy) != Z_OK) {
      throw Error("zlib: deflateInit2 failed (level " + std::to_string(level) + ")");
    }
    state.ready = true;
    state.level = level;
    state.strategy = strategy;
  } else if (deflateReset(&z) != Z_OK) {
    throw Error("zlib: deflateReset failed");
  }

  const std::size_t start = out.size();
  const std::size_t bound = deflateBound(&z, static_cast<uLong>(size));
  out.resize(start + 2 + bound + 4);
  const std::uint16_t header = zlib_header(level, strategy);
  out[start] = static_cast<std::uint8_t>(header >> 8);
  out[start + 1] = static_cast<std::uint8_t>(header & 0xff);
  z.next_in = const_cast<Bytef*>(src);
  z.avail_in = static_cast<uInt>(size);
  z.next_out = out.data() + start + 2;
  z.avail_out = static_cast<uInt>(bound);
  // deflateBound guarantees that one Z_FINISH call with this much room completes the stream.
  const int rc = deflate(&z, Z_FINISH);
  if (rc != Z_STREAM_END) throw Error(zlib_message(z, "deflate did not finish"));
  std::size_t end = start + 2 + (bound - z.avail_out);
  const std::uint32_t adler = adler32_of(src, size);
  for (int shift = 24; shift >= 0; shift -= 8) {
    out[end++] = static_cast<std::uint8_t>(adler >> shift);  // big-endian, RFC 1950
  }
  out.resize(end);
}

std::string inflate_exact(const std::uint8_t* src, std::size_t src_size, std::uint8_t* dst,
                          std::size_t dst_size) {
  if (src_size > kMaxBytes || dst_size > kMaxBytes) return "chunk too large for zlib";
  // The zlib wrapper is checked here and the body inflated raw, for the same reason as above.
  if (src_size < 2 + 4) return "zlib: stream of " + std::to_string(src_size) + " bytes too short";
  const unsigned cmf = src[0];
  const unsigned flg = src[1];
  if ((cmf & 0x0f) != 8 || (cmf >> 4) > 7 || (cmf * 256 + flg) % 31 != 0) {
    return "zlib: incorrect header check";
  }
  if ((flg & 0x20) != 0) return "zlib: the stream needs a preset dictionary";

  thread_local InflateState state;
  z_stream& z = state.stream;
  if (!state.ready) {
    z = z_stream{};
    if (inflateInit2(&z, -15) != Z_OK) return "zlib: inflateInit2 failed";
    state.ready = true;
  } else if (inflateReset(&z) != Z_OK) {
    return "zlib: inflateReset failed";
  }
  z.next_in = const_cast<Bytef*>(src + 2);
  z.avail_in = static_cast<uInt>(src_size - 2);
  z.next_out = dst;
  z.avail_out = static_cast<uInt>(dst_size);
  int rc = inflate(&z, Z_FINISH);
  if (rc == Z_BUF_ERROR && z.avail_out == 0 && z.avail_in > 0) {
    // Output full and input left: either the stream ends right here (the input left is the
    // trailer) or it is longer than the chunk. Decode into a scratch byte to tell which.
    std::uint8_t scratch = 0;
    z.next_out = &scratch;
    z.avail_out = 1;
    rc = inflate(&z, Z_FINISH);
    if (rc != Z_STREAM_END || z.avail_out != 1) {
      if (rc == Z_DATA_ERROR) return zlib_message(z, "invalid data");
      return "decodes to more than " + std::to_string(dst_size) + " bytes";
    }
  }
  switch (rc) {
    case Z_STREAM_END:
      break;
    case Z_DATA_ERROR:
      return zlib_message(z, "invalid data");
    case Z_MEM_ERROR:
      return "zlib: out of memory";
    case Z_BUF_ERROR:
    case Z_OK:
      return "the stream ends early (" + std::to_string(dst_size - z.avail_out) + " of " +
             std::to_string(dst_size) + " bytes decoded)";
    default:
      return zlib_message(z, "inflate failed");
  }
  const std::size_t decoded = dst_size - z.avail_out;
  if (decoded != dst_size) {
    return "decodes to " + std::to_string(decoded) + " bytes, expected " + std::to_string(dst_size);
  }
  if (z.avail_in < 4) return "zlib: the Adler-32 trailer is missing";
  const std::uint8_t* trailer = z.next_in;
  const std::uint32_t stored = std::uint32_t{trailer[0]} << 24 | std::uint32_t{trailer[1]} << 16 |
                               std::uint32_t{trailer[2]} << 8 | std::uint32_t{trailer[3]};
  if (stored != adler32_of(dst, dst_size)) return "zlib: incorrect data check";
  return {};
}

}  // namespace seegrasp::dataset::detail
