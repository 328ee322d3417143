#pragma once
#include <cstddef>
#include <cstdint>

namespace tvcast {

// Grid size in voxels, each >= 1.
struct Dims {
  int x = 0, y = 0, z = 0;
  std::size_t count() const { return std::size_t(x) * std::size_t(y) * std::size_t(z); }
  // index space, 0 <= i < x, 0 <= j < y, 0 <= k < z; x fastest
  std::size_t linear(int i, int j, int k) const {
    return (std::size_t(k) * std::size_t(y) + std::size_t(j)) * std::size_t(x) + std::size_t(i);
  }
  bool operator==(const Dims&) const = default;
};

}  // namespace tvcast
