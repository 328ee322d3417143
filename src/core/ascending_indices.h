#pragma once
#include <cstdint>
#include <memory>
#include <vector>

namespace tvcast {

// An ascending list of indices (voxels or cells changed at one frame) stored as gaps in LEB128
// varints: about one byte per index where changes are dense, instead of four. The builders of the
// TRL and of the cell activity keep one list per frame until they group the changes by index.
// Alloc: the bytes' allocator (a list copied at its final size into a HugePagePool, for one).
template <class Alloc = std::allocator<std::uint8_t>>
class BasicAscendingIndices {
 public:
  BasicAscendingIndices() = default;
  explicit BasicAscendingIndices(const Alloc& alloc) : bytes_(alloc) {}
  // i > the last index pushed (the first may be any index >= 0).
  void push(std::uint32_t i) {
    std::uint32_t gap = i - next_;
    while (gap >= 0x80) {
      bytes_.push_back(std::uint8_t(gap | 0x80));
      gap >>= 7;
    }
    bytes_.push_back(std::uint8_t(gap));
    next_ = i + 1;
    ++count_;
  }
  // push() of idx[0..n), ascending, each above the last index pushed; the bytes written through a
  // local pointer (push_back's byte stores make the compiler reload the vector after each).
  void pushAll(const std::uint32_t* idx, std::size_t n) {
    if (!n) return;
    const std::size_t at = bytes_.size();
    bytes_.resize(at + 5 * n);  // at most 5 bytes per gap
    std::uint8_t* const begin = bytes_.data() + at;
    std::uint8_t* out = begin;
    std::uint32_t next = next_;
    for (std::size_t e = 0; e < n; ++e) {
      std::uint32_t gap = idx[e] - next;
      for (; gap >= 0x80; gap >>= 7) *out++ = std::uint8_t(gap | 0x80);
      *out++ = std::uint8_t(gap);
      next = idx[e] + 1;
    }
    bytes_.resize(at + std::size_t(out - begin));
    next_ = next;
    count_ += n;
  }
  // Appends another list whose indices all exceed this one's: its first index is re-coded against
  // this list's last, the rest of its bytes are copied.
  void append(const BasicAscendingIndices& o) {
    if (o.empty()) return;
    std::size_t b = 0;
    const std::uint32_t first = readGap(o.bytes_, b);  // o's gaps start from 0
    push(first);
    bytes_.insert(bytes_.end(), o.bytes_.begin() + std::ptrdiff_t(b), o.bytes_.end());
    count_ += o.count_ - 1;
    next_ = o.next_;
  }
  // This list becomes a copy of o (its bytes allocated once, at their size).
  template <class A>
  void assign(const BasicAscendingIndices<A>& o) {
    bytes_.assign(o.bytes_.begin(), o.bytes_.end());
    next_ = o.next_;
    count_ = o.count_;
  }
  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  void clear() {
    bytes_.clear();
    next_ = 0;
    count_ = 0;
  }
  std::size_t bytes() const { return bytes_.size(); }
  void reserveBytes(std::size_t n) { bytes_.reserve(n); }

  // fn(index) for every index, ascending.
  template <class F>
  void forEach(F&& fn) const {
    std::uint32_t at = 0;
    for (std::size_t b = 0; b < bytes_.size();) {
      at += readGap(bytes_, b);
      fn(at);
      ++at;
    }
  }

 private:
  template <class A>
  friend class BasicAscendingIndices;
  static std::uint32_t readGap(const std::vector<std::uint8_t, Alloc>& bytes, std::size_t& b) {
    std::uint32_t gap = 0;
    for (int shift = 0;; shift += 7) {
      const std::uint8_t x = bytes[b++];
      gap |= std::uint32_t(x & 0x7F) << shift;
      if (!(x & 0x80)) return gap;
    }
  }

  std::vector<std::uint8_t, Alloc> bytes_;
  std::uint32_t next_ = 0;
  std::size_t count_ = 0;
};

using AscendingIndices = BasicAscendingIndices<>;

}  // namespace tvcast
