#pragma once
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>

#include <glm/vec3.hpp>

#include "core/large_allocator.h"
#include "core/ranked_bits.h"
#include "trl/trl.h"

namespace tvcast {

// The interpolation cells of a box whose samples read a changing voxel of a TRL (one with more
// than one code): a voxel of the cell's 8 corners, or with `stencil` = 1 of the 4 x 4 x 4 voxels
// around it (a shaded sample's gradients; clipped to the grid). Only these cells can change at
// any frame, so the cell activity's build keeps its per-cell state for them alone, numbered by
// their rank among them: memory in proportion to what changes, not to the box. One bit per cell
// of the box's range of linear cell indices, in 64-cell words, with per word the set bits before
// it (core/ranked_bits.h).
class ChangingCells {
 public:
  // Raw pointers for hot loops (a byte store may alias any member, so members are read once).
  struct Ranks {
    const std::uint64_t* words = nullptr;
    const std::uint32_t* base = nullptr;
    std::size_t word0 = 0, wordCount = 0;  // words[w] holds cells (word0 + w) * 64 .. + 63
    bool has(std::size_t cell) const {
      const std::size_t w = (cell >> 6) - word0;  // wraps above wordCount below the range
      return w < wordCount && ((words[w] >> (cell & 63)) & 1u);
    }
    // Rank of a cell among the set ones; has(cell) must hold.
    std::size_t rank(std::size_t cell) const {
      const std::size_t w = (cell >> 6) - word0;
      return base[w] + setBitsBelowInWord(words[w], cell);
    }
  };

  ChangingCells() = default;
  // The cells lo..hi (inclusive cell indices, 0 <= lo <= hi < the cell grid's dims) of trl's grid.
  // `threads` (0: all cores) share the planes; the result is the same for any number.
  static ChangingCells build(const Trl& trl, const glm::ivec3& lo, const glm::ivec3& hi, int stencil, int threads);

  Ranks ranks() const { return {words_.data(), rankBase_.data(), word0_, words_.size()}; }
  bool has(std::size_t cell) const { return ranks().has(cell); }
  std::size_t rank(std::size_t cell) const { return ranks().rank(cell); }
  std::size_t count() const { return count_; }
  // fn(cell, its rank) for the set cells of [first, end), ascending.
  template <class Fn>
  void forEachIn(std::size_t first, std::size_t end, const Fn& fn) const {
    const std::size_t lo = std::max(first, word0_ * 64), hi = std::min(end, (word0_ + words_.size()) * 64);
    if (lo >= hi) return;
    for (std::size_t w = lo >> 6; w <= (hi - 1) >> 6; ++w) {
      const std::uint64_t word = words_[w - word0_];
      std::uint64_t bits = bitsWithin(word, w, lo, hi);
      if (!bits) continue;  // sparse sets: most words are empty
      std::size_t r = rankBase_[w - word0_] + setBitsBelowInWord(word, w * 64 + std::size_t(std::countr_zero(bits)));
      for (; bits; bits &= bits - 1, ++r) fn(w * 64 + std::size_t(std::countr_zero(bits)), r);
    }
  }
  std::size_t bytes() const { return words_.size() * 8 + rankBase_.size() * 4; }

 private:
  std::size_t word0_ = 0;
  LargeVector<std::uint64_t> words_;
  LargeVector<std::uint32_t> rankBase_;
  std::size_t count_ = 0;
};

// Bit ci - lo.x of row cj - lo.y of `out` (rows of (hi.x - lo.x + 64) / 64 words) for the cells
// of plane ck within lo..hi (inclusive cell indices) of the cell grid of `voxels`: whether a voxel
// their samples read (voxels ci - stencil .. ci + 1 + stencil on each axis, clipped to the grid)
// has its bit set in `voxelBits` (bit v % 64 of word v / 64). Separable OR, 64 cells at a time: per
// voxel row over z, then over the columns a cell reads, then over y. For the cells that read a
// changing voxel, and for those that read a voxel changed at a frame.
void cellsReadingSetVoxels(const std::uint64_t* voxelBits, const Dims& voxels, int stencil, int ck,
                           const glm::ivec3& lo, const glm::ivec3& hi, std::uint64_t* out);

}  // namespace tvcast
