#pragma once
#include <cstdint>
#include <vector>

namespace tvcast {

// An ascending list of indices (voxels or cells changed at one frame) stored as gaps in LEB128
// varints: about one byte per index where changes are dense, instead of four. The builders of the
// TRL and of the cell activity keep one list per frame until they group the changes by index.
class AscendingIndices {
 public:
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
  // Appends another list whose indices all exceed this one's: its first index is re-coded against
  // this list's last, the rest of its bytes are copied.
  void append(const AscendingIndices& o) {
    if (o.empty()) return;
    std::size_t b = 0;
    const std::uint32_t first = readGap(o.bytes_, b);  // o's gaps start from 0
    push(first);
    bytes_.insert(bytes_.end(), o.bytes_.begin() + std::ptrdiff_t(b), o.bytes_.end());
    count_ += o.count_ - 1;
    next_ = o.next_;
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
  static std::uint32_t readGap(const std::vector<std::uint8_t>& bytes, std::size_t& b) {
    std::uint32_t gap = 0;
    for (int shift = 0;; shift += 7) {
      const std::uint8_t x = bytes[b++];
      gap |= std::uint32_t(x & 0x7F) << shift;
      if (!(x & 0x80)) return gap;
    }
  }

  std::vector<std::uint8_t> bytes_;
  std::uint32_t next_ = 0;
  std::size_t count_ = 0;
};

}  // namespace tvcast
