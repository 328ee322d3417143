#pragma once
#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <new>

namespace tvcast {

// A large array of bytes that reads as zero, from anonymous pages mapped for it (zero by the
// kernel, resident only once written), marked for transparent huge pages as LargeAllocator's:
// for a mask over a whole grid of which a pass writes a part. Not copyable.
class ZeroedPages {
 public:
  explicit ZeroedPages(std::size_t bytes) : bytes_(bytes ? bytes : 1) {
    void* p = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    madvise(p, bytes_, MADV_HUGEPAGE);  // a hint: refused, the pages are small
    data_ = static_cast<std::uint8_t*>(p);
  }
  ~ZeroedPages() { munmap(data_, bytes_); }
  ZeroedPages(const ZeroedPages&) = delete;
  ZeroedPages& operator=(const ZeroedPages&) = delete;

  std::uint8_t* data() { return data_; }
  // The pages as 64-bit words (mmap's pages are aligned for them), (bytes + 7) / 8 of them in use.
  std::uint64_t* words() { return reinterpret_cast<std::uint64_t*>(data_); }

 private:
  std::size_t bytes_;
  std::uint8_t* data_ = nullptr;
};

}  // namespace tvcast
