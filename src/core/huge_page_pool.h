#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <mutex>
#include <new>
#include <vector>

#include "core/large_allocator.h"

namespace tvcast {

// Memory for many small arrays that live and die together (the per-frame lists of a build), cut
// from blocks on transparent huge pages and freed with the pool. Each array is handed its bytes
// once, at its final size (a list grown elsewhere and copied in), so nothing is lost to growth. On
// the benchmark VM a fresh 4 KiB page costs about 5 us to fault (0.8 GB/s); lists of tens of MB from
// the heap spent a good part of the cell activity's build in faults. Thread-safe; not copyable.
class HugePagePool {
 public:
  HugePagePool() = default;
  HugePagePool(const HugePagePool&) = delete;
  HugePagePool& operator=(const HugePagePool&) = delete;
  ~HugePagePool() { release(); }

  // `bytes` (> 0) aligned to 16 bytes, valid until release().
  void* allocate(std::size_t bytes) {
    bytes = (bytes + 15) / 16 * 16;
    const std::lock_guard<std::mutex> lock(mutex_);
    if (bytes > left_) {
      // Blocks double from one huge page to 64 MiB: a small build keeps one page.
      const std::size_t next = std::min(kMaxBlock, kHugePage << std::min<std::size_t>(blocks_.size(), 5));
      const std::size_t size = roundedToHugePages(std::max(bytes, next));
      void* p = allocateOnHugePages(size);
      blocks_.push_back(p);
      at_ = static_cast<std::byte*>(p);
      left_ = size;
    }
    void* out = at_;
    at_ += bytes;
    left_ -= bytes;
    return out;
  }
  // Frees every block; what was allocated from them is gone.
  void release() {
    for (void* p : blocks_) std::free(p);
    blocks_.clear();
    at_ = nullptr;
    left_ = 0;
  }

 private:
  static constexpr std::size_t kMaxBlock = std::size_t(64) << 20;
  std::mutex mutex_;
  std::vector<void*> blocks_;
  std::byte* at_ = nullptr;
  std::size_t left_ = 0;
};

// A std::allocator drawing from a HugePagePool; deallocation leaves the memory to the pool.
template <class T>
struct PoolAllocator {
  using value_type = T;
  explicit PoolAllocator(HugePagePool* pool) noexcept : pool(pool) {}
  template <class U>
  PoolAllocator(const PoolAllocator<U>& o) noexcept : pool(o.pool) {}
  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(pool->allocate(n * sizeof(T)));
  }
  void deallocate(T*, std::size_t) noexcept {}
  template <class U>
  bool operator==(const PoolAllocator<U>& o) const noexcept { return pool == o.pool; }

  HugePagePool* pool;
};

}  // namespace tvcast
