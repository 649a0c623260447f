#include "chunk_cache.hpp"

#include <cstring>

namespace seegrasp::dataset::detail {

bool ChunkCache::get(const Key& key, std::size_t offset, std::size_t size, std::uint8_t* dst) {
  if (capacity_ == 0) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = index_.find(key);
  if (it == index_.end()) return false;
  lru_.splice(lru_.begin(), lru_, it->second);
  std::memcpy(dst, it->second->bytes.data() + offset, size);
  return true;
}

void ChunkCache::put(const Key& key, const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() > capacity_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (index_.count(key) != 0) return;  // another thread got there first
  std::vector<std::uint8_t> storage;
  while (!lru_.empty() && bytes_ + bytes.size() > capacity_) {
    // Reuse the evicted buffer: after warm-up the cache allocates nothing.
    bytes_ -= lru_.back().bytes.size();
    index_.erase(lru_.back().key);
    storage = std::move(lru_.back().bytes);
    lru_.pop_back();
  }
  storage.assign(bytes.begin(), bytes.end());
  lru_.push_front(Cached{key, std::move(storage)});
  index_.emplace(key, lru_.begin());
  bytes_ += bytes.size();
}

}  // namespace seegrasp::dataset::detail
