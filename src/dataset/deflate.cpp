#include "deflate.hpp"

#include <zlib.h>

#include <limits>

#include "seegrasp/core/error.hpp"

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

std::string zlib_message(const z_stream& z, const char* fallback) {
  return std::string("zlib: ") + (z.msg != nullptr ? z.msg : fallback);
}

}  // namespace

void deflate_append(const std::uint8_t* src, std::size_t size, int level, bool run_length,
                    std::vector<std::uint8_t>& out) {
  if (size > kMaxBytes / 2)
    throw Error("zlib: chunk of " + std::to_string(size) + " bytes too large");
  thread_local DeflateState state;
  const int strategy = run_length ? Z_RLE : Z_DEFAULT_STRATEGY;
  z_stream& z = state.stream;
  if (!state.ready || state.level != level || state.strategy != strategy) {
    if (state.ready) deflateEnd(&z);
    state.ready = false;
    z = z_stream{};
    // windowBits 15 (not +16): the zlib wrapper with its Adler-32, as HDF5's filter writes it.
    if (deflateInit2(&z, level, Z_DEFLATED, 15, 8, strategy) != Z_OK) {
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
  out.resize(start + bound);
  z.next_in = const_cast<Bytef*>(src);
  z.avail_in = static_cast<uInt>(size);
  z.next_out = out.data() + start;
  z.avail_out = static_cast<uInt>(bound);
  // deflateBound guarantees that one Z_FINISH call with this much room completes the stream.
  const int rc = deflate(&z, Z_FINISH);
  if (rc != Z_STREAM_END) throw Error(zlib_message(z, "deflate did not finish"));
  out.resize(start + (bound - z.avail_out));
}

std::string inflate_exact(const std::uint8_t* src, std::size_t src_size, std::uint8_t* dst,
                          std::size_t dst_size) {
  if (src_size > kMaxBytes || dst_size > kMaxBytes) return "chunk too large for zlib";
  thread_local InflateState state;
  z_stream& z = state.stream;
  if (!state.ready) {
    z = z_stream{};
    if (inflateInit2(&z, 15) != Z_OK) return "zlib: inflateInit2 failed";
    state.ready = true;
  } else if (inflateReset(&z) != Z_OK) {
    return "zlib: inflateReset failed";
  }

  z.next_in = const_cast<Bytef*>(src);
  z.avail_in = static_cast<uInt>(src_size);
  z.next_out = dst;
  z.avail_out = static_cast<uInt>(dst_size);
  int rc = inflate(&z, Z_FINISH);
  if (rc == Z_BUF_ERROR && z.avail_out == 0 && z.avail_in > 0) {
    // Output full and input left: only the Adler-32 trailer may remain, or the stream is longer
    // than the chunk. Decode into a scratch byte to tell which.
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
    case Z_NEED_DICT:
      return "zlib: the stream needs a preset dictionary";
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
  return {};
}

}  // namespace seegrasp::dataset::detail
