#pragma once
#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

namespace tvcast {

// A std::allocator for the large arrays of voxels and cells: an array of kLargeBytes or more is
// aligned to 2 MiB and marked for transparent huge pages (madvise MADV_HUGEPAGE; Linux's default
// "madvise" mode uses them only where asked), so touching a 512^3 frame faults 64 times instead
// of 32 768 (on the benchmark VM, page faults made up most of a 134 MB frame's first fill).
// Smaller arrays come from operator new as usual.
inline constexpr std::size_t kLargeBytes = std::size_t(8) << 20;
inline constexpr std::size_t kHugePage = std::size_t(2) << 20;

inline constexpr std::size_t roundedToHugePages(std::size_t bytes) {
  return (bytes + kHugePage - 1) / kHugePage * kHugePage;
}
// From kLargeBytes on, every array; below it, an array that rounding up to huge pages grows by at
// most an eighth (so none below 16/9 MiB). One just below a multiple of 2 MiB would otherwise fault
// in 4 KiB pages at the VM's 0.8 GB/s: the 8.34 MB rank words of a 512^3 grid's cells 2 036 times,
// the 1.9 to 2.0 MiB cursors, values and frames of fireball's TRL codes about 1 500 times in all.
inline constexpr bool onHugePages(std::size_t bytes) {
  return bytes >= kLargeBytes || (bytes > 0 && (roundedToHugePages(bytes) - bytes) * 8 <= bytes);
}

// `bytes` rounded up to whole huge pages, aligned to one and marked for them (madvise
// MADV_HUGEPAGE: a hint; refused, the pages are small); free with std::free.
inline void* allocateOnHugePages(std::size_t bytes) {
  const std::size_t rounded = roundedToHugePages(bytes);
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (!p) throw std::bad_alloc();
  madvise(p, rounded, MADV_HUGEPAGE);
  return p;
}

template <class T>
struct LargeAllocator {
  using value_type = T;
  LargeAllocator() = default;
  template <class U>
  LargeAllocator(const LargeAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    const std::size_t bytes = n * sizeof(T);
    if (!onHugePages(bytes)) return static_cast<T*>(::operator new(bytes));
    return static_cast<T*>(allocateOnHugePages(bytes));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (!onHugePages(n * sizeof(T))) ::operator delete(p);
    else std::free(p);
  }
  template <class U>
  bool operator==(const LargeAllocator<U>&) const noexcept { return true; }
};

template <class T>
using LargeVector = std::vector<T, LargeAllocator<T>>;

// For a temporary array of n elements (a vector of a LargeAllocator's): from a quarter of a huge
// page on, its capacity rounded up to whole huge pages, so that it takes them whatever the
// rounding costs (it is freed soon after; a 1 MB one faults once instead of 256 times).
template <class Vector>
void reserveOnHugePages(Vector& v, std::size_t n) {
  using T = typename Vector::value_type;
  if (n * sizeof(T) >= kHugePage / 4) v.reserve(roundedToHugePages(n * sizeof(T)) / sizeof(T));
}

}  // namespace tvcast
