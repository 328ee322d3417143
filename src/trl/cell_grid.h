#pragma once
#include <cstdint>
#include <vector>

#include "core/dims.h"

namespace tvcast {

// One flag per interpolation cell of a grid (a plain acceleration grid, as pbrt's majorant grid).
// Cell (i, j, k) spans voxels i..i+1, j..j+1, k..k+1; an axis of one voxel has one cell.
struct CellGrid {
  Dims cells;
  std::vector<std::uint8_t> flag;  // 1: the cell may contribute

  static Dims cellDims(const Dims& voxels) {
    return {voxels.x > 1 ? voxels.x - 1 : 1, voxels.y > 1 ? voxels.y - 1 : 1, voxels.z > 1 ? voxels.z - 1 : 1};
  }
  explicit CellGrid(const Dims& voxels = {1, 1, 1}) : cells(cellDims(voxels)), flag(cells.count(), 0) {}
  bool at(std::size_t cell) const { return flag[cell] != 0; }

  // Linear indices of the 8 corner voxels of cell (i, j, k) of a grid of `voxels` (edge voxels
  // repeat on axes of one voxel).
  static void corners(const Dims& voxels, int i, int j, int k, std::size_t o[8]) {
    const std::size_t sx = voxels.x > 1 ? 1 : 0, sy = voxels.y > 1 ? std::size_t(voxels.x) : 0;
    const std::size_t sz = voxels.z > 1 ? std::size_t(voxels.x) * std::size_t(voxels.y) : 0;
    const std::size_t b = voxels.linear(i, j, k);
    o[0] = b, o[1] = b + sx, o[2] = b + sy, o[3] = b + sx + sy;
    o[4] = b + sz, o[5] = b + sx + sz, o[6] = b + sy + sz, o[7] = b + sx + sy + sz;
  }
};

// The cells of a grid of `voxels` whose 8 corner voxels are all set in `voxelFlags` (one byte per
// voxel, x fastest; a region's voxels inside it): flag 1.
inline CellGrid cellsInside(const std::vector<std::uint8_t>& voxelFlags, const Dims& voxels) {
  CellGrid g(voxels);
  std::size_t o[8];
  for (int k = 0; k < g.cells.z; ++k)
    for (int j = 0; j < g.cells.y; ++j)
      for (int i = 0; i < g.cells.x; ++i) {
        CellGrid::corners(voxels, i, j, k, o);
        std::uint8_t all = 1;
        for (const std::size_t v : o) all &= voxelFlags[v];
        g.flag[g.cells.linear(i, j, k)] = all;
      }
  return g;
}

}  // namespace tvcast
