// A map bounded by the bytes its values hold, which evicts the least recently used entries to
// stay inside the bound. Values are shared and immutable, so that an entry evicted while a
// request still uses it stays valid for that request. Safe to use from every worker thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>

namespace mocarc::server {

struct CacheStats {
  std::uint64_t hits = 0, misses = 0, evictions = 0;
  std::size_t entries = 0, bytes = 0, capacity_bytes = 0;
};

template <typename Key, typename Value, typename Hash = std::hash<Key>>
class LruCache {
 public:
  explicit LruCache(std::size_t capacity_bytes) : capacity_bytes_(capacity_bytes) {}

  // The value, counted as a hit, or nullptr, counted as a miss.
  std::shared_ptr<const Value> find(const Key& key) {
    const std::lock_guard lock(mutex_);
    const auto found = by_key_.find(key);
    if (found == by_key_.end()) {
      ++misses_;
      return nullptr;
    }
    ++hits_;
    order_.splice(order_.begin(), order_, found->second);
    return found->second->value;
  }

  // Keeps `value`, said to hold `bytes`, in place of any entry of the same key, and evicts the
  // least recently used entries beyond the bound; a value larger than the whole bound is not
  // kept.
  void insert(const Key& key, std::shared_ptr<const Value> value, std::size_t bytes) {
    if (!value || bytes > capacity_bytes_) return;
    const std::lock_guard lock(mutex_);
    if (const auto found = by_key_.find(key); found != by_key_.end()) {
      bytes_ -= found->second->bytes;
      order_.erase(found->second);
      by_key_.erase(found);
    }
    while (bytes_ > capacity_bytes_ - bytes && !order_.empty()) {
      bytes_ -= order_.back().bytes;
      by_key_.erase(order_.back().key);
      order_.pop_back();
      ++evictions_;
    }
    bytes_ += bytes;
    order_.push_front(Entry{key, std::move(value), bytes});
    by_key_.emplace(key, order_.begin());
  }

  CacheStats stats() const {
    const std::lock_guard lock(mutex_);
    return CacheStats{hits_, misses_, evictions_, by_key_.size(), bytes_, capacity_bytes_};
  }

 private:
  struct Entry {
    Key key;
    std::shared_ptr<const Value> value;
    std::size_t bytes;
  };
  using Order = std::list<Entry>;  // most recently used first

  const std::size_t capacity_bytes_;
  mutable std::mutex mutex_;
  Order order_;
  std::unordered_map<Key, typename Order::iterator, Hash> by_key_;
  std::size_t bytes_ = 0;
  std::uint64_t hits_ = 0, misses_ = 0, evictions_ = 0;
};

}  // namespace mocarc::server
