#pragma once
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "core/dims.h"
#include "core/parallel.h"

namespace tvcast {

// A summed-volume table (Crow 1984) over a grid of flags: how many are set in any box of the grid,
// in 8 loads. Counts are kept in 32 bits, so the grid has fewer than 2^32 elements.
class SummedVolume {
 public:
  // flag(i, j, k) for each element of `dims` (0 <= i < dims.x, ...); on `threads` threads (0: all
  // cores), the same table for any number. Throws std::length_error for 2^32 elements or more.
  template <class Flag>
  void build(const Dims& dims, int threads, const Flag& flag);
  const Dims& dims() const { return dims_; }
  // Flags set in elements lo..hi (inclusive; 0 <= lo <= hi < dims on each axis).
  std::uint64_t count(const int lo[3], const int hi[3]) const {
    const std::size_t sx = std::size_t(dims_.x) + 1, sxy = sx * (std::size_t(dims_.y) + 1);
    const std::size_t x0 = std::size_t(lo[0]), x1 = std::size_t(hi[0]) + 1;
    const std::size_t y0 = std::size_t(lo[1]) * sx, y1 = (std::size_t(hi[1]) + 1) * sx;
    const std::size_t z0 = std::size_t(lo[2]) * sxy, z1 = (std::size_t(hi[2]) + 1) * sxy;
    const std::uint32_t* s = sums_.data();
    // Modulo 2^32, which holds the true count.
    const std::uint32_t top = s[z1 + y1 + x1] - s[z1 + y1 + x0] - s[z1 + y0 + x1] + s[z1 + y0 + x0];
    const std::uint32_t bottom = s[z0 + y1 + x1] - s[z0 + y1 + x0] - s[z0 + y0 + x1] + s[z0 + y0 + x0];
    return std::uint32_t(top - bottom);
  }

 private:
  Dims dims_;
  std::vector<std::uint32_t> sums_;  // (dims + 1) per axis, x fastest: flags set with every index below
};

template <class Flag>
void SummedVolume::build(const Dims& dims, int threads, const Flag& flag) {
  if (dims.count() >= (std::size_t(1) << 32)) throw std::length_error("summed-volume table: 2^32 elements or more");
  dims_ = dims;
  const std::size_t sx = std::size_t(dims.x) + 1, sxy = sx * (std::size_t(dims.y) + 1);
  sums_.assign(sxy * (std::size_t(dims.z) + 1), 0);
  std::uint32_t* s = sums_.data();
  // Per plane k + 1 the sums within grid plane k, on the planes' threads; then along z, row by row.
  forEachIndex(dims.z, threads, [&](int k) {
    std::uint32_t* plane = s + (std::size_t(k) + 1) * sxy;
    for (int j = 0; j < dims.y; ++j) {
      std::uint32_t row = 0;
      std::uint32_t* out = plane + (std::size_t(j) + 1) * sx;
      const std::uint32_t* above = out - sx;
      for (int i = 0; i < dims.x; ++i) {
        row += flag(i, j, k) ? 1u : 0u;
        out[i + 1] = above[i + 1] + row;
      }
    }
  });
  forEachIndex(dims.y, threads, [&](int j) {
    for (int k = 1; k < dims.z; ++k) {
      std::uint32_t* out = s + (std::size_t(k) + 1) * sxy + (std::size_t(j) + 1) * sx;
      const std::uint32_t* below = out - sxy;
      for (std::size_t i = 1; i < sx; ++i) out[i] += below[i];
    }
  });
}

}  // namespace tvcast
