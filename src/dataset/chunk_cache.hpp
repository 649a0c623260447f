#pragma once
// Internal: the reader's cache of decompressed image chunks, shared by the threads that read
// batches: least recently used evicted first, bounded by a byte budget
// (ReaderOptions::cache_bytes). An insertion reuses the image buffer of the chunk it evicts.
//
// Threading: thread-safe; its own mutex, independent of the HDF5 lock.
#include <cstddef>
#include <cstdint>
#include <list>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

namespace seegrasp::dataset::detail {

class ChunkCache {
 public:
  // (demo position in the reader, chunk index); the target image uses its own chunk index.
  using Key = std::pair<std::size_t, std::uint64_t>;

  // `capacity_bytes` = 0 disables the cache.
  explicit ChunkCache(std::size_t capacity_bytes) : capacity_(capacity_bytes) {}

  // Copies `size` bytes from `offset` of the cached chunk into `dst`; false if it is not cached.
  bool get(const Key& key, std::size_t offset, std::size_t size, std::uint8_t* dst);
  // Caches a copy of `bytes` (unless larger than the whole budget or already cached).
  void put(const Key& key, const std::vector<std::uint8_t>& bytes);

 private:
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      return std::hash<std::uint64_t>()(k.second * 0x9e3779b97f4a7c15ULL ^ k.first);
    }
  };
  struct Cached {
    Key key;
    std::vector<std::uint8_t> bytes;
  };

  std::size_t capacity_;
  std::mutex mutex_;
  std::list<Cached> lru_;  // front: most recent
  std::unordered_map<Key, std::list<Cached>::iterator, KeyHash> index_;
  std::size_t bytes_ = 0;
};

}  // namespace seegrasp::dataset::detail
