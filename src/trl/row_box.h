#pragma once
#include <algorithm>
#include <climits>
#include <cstddef>
#include <optional>

#include <glm/glm.hpp>

#include "core/box.h"
#include "core/dims.h"

namespace tvcast {

// The index-space box (inclusive voxel indices) of the voxels added.
struct BoxAccumulator {
  glm::ivec3 lo{INT_MAX}, hi{INT_MIN};
  void add(int i, int j, int k) {
    lo = glm::min(lo, glm::ivec3(i, j, k));
    hi = glm::max(hi, glm::ivec3(i, j, k));
  }
  void join(const BoxAccumulator& o) {
    lo = glm::min(lo, o.lo);
    hi = glm::max(hi, o.hi);
  }
  std::optional<Box> box() const {
    if (lo.x > hi.x) return std::nullopt;
    return Box{glm::dvec3(lo), glm::dvec3(hi)};
  }
};

// The box of voxels given by linear index (x fastest), gathered a row at a time: one division
// per row, not per voxel, when they come in ascending order (any order gives the same box). Call
// flush() before reading `box`.
struct RowBox {
  BoxAccumulator box;
  void add(std::size_t v, const Dims& d) {
    if (v < rowStart_ || v >= rowEnd_) {
      flush();
      const std::size_t row = v / std::size_t(d.x);
      rowStart_ = row * std::size_t(d.x);
      rowEnd_ = rowStart_ + std::size_t(d.x);
      j_ = int(row % std::size_t(d.y));
      k_ = int(row / std::size_t(d.y));
    }
    const int i = int(v - rowStart_);
    a_ = std::min(a_, i);
    b_ = std::max(b_, i);
  }
  void flush() {
    if (a_ <= b_) {
      box.add(a_, j_, k_);
      box.add(b_, j_, k_);
    }
    a_ = INT_MAX;
    b_ = INT_MIN;
  }

 private:
  std::size_t rowStart_ = 1, rowEnd_ = 0;  // the row being gathered: voxels [rowStart_, rowEnd_)
  int j_ = 0, k_ = 0, a_ = INT_MAX, b_ = INT_MIN;
};

}  // namespace tvcast
