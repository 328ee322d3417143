#pragma once
#include <cstdint>
#include <vector>

#include "dims.h"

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
};

}  // namespace tvcast
