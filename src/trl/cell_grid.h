#pragma once
#include <cstdint>
#include <vector>

#include "core/dims.h"
#include "core/large_allocator.h"

namespace tvcast {

// One flag per interpolation cell of a grid (a plain acceleration grid, as pbrt's majorant grid).
// Cell (i, j, k) spans voxels i..i+1, j..j+1, k..k+1; an axis of one voxel has one cell.
struct CellGrid {
  Dims cells;
  // Non-zero: the cell may contribute (a region's: kCellInside, kCellPartial). In huge pages
  // (core/large_allocator.h): a 512^3 grid's is 134 MB.
  LargeVector<std::uint8_t> flag;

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

  // The value ranges of the cells ci = i0..i1 of cell row (cj, ck) over their 8 corner voxels (edge
  // voxels repeat on axes of one voxel, as corners()): lo[ci - i0], hi[ci - i0], typed values.
  // A row at a time, so that the compiler vectorizes it.
  template <class T>
  static void rowRanges(const T* v, const Dims& d, int cj, int ck, int i0, int i1, T* lo, T* hi) {
    const std::size_t sy = d.y > 1 ? std::size_t(d.x) : 0;
    const std::size_t sz = d.z > 1 ? std::size_t(d.x) * std::size_t(d.y) : 0;
    const T* a = v + d.linear(i0, cj, ck);
    const T *b = a + sy, *c = a + sz, *e = a + sy + sz;
    const int n = i1 - i0 + 1;
    auto lower = [](T x, T y) { return y < x ? y : x; };
    auto upper = [](T x, T y) { return x < y ? y : x; };
    if (d.x > 1) {
      for (int m = 0; m < n; ++m) {
        lo[m] = lower(lower(lower(a[m], a[m + 1]), lower(b[m], b[m + 1])), lower(lower(c[m], c[m + 1]), lower(e[m], e[m + 1])));
        hi[m] = upper(upper(upper(a[m], a[m + 1]), upper(b[m], b[m + 1])), upper(upper(c[m], c[m + 1]), upper(e[m], e[m + 1])));
      }
    } else {
      for (int m = 0; m < n; ++m) {
        lo[m] = lower(lower(a[m], b[m]), lower(c[m], e[m]));
        hi[m] = upper(upper(a[m], b[m]), upper(c[m], e[m]));
      }
    }
  }
};

// A region's cells (render/sample_region.h): the region holds none of a cell's points, all of
// them, or some (a caster then tests each sample). `CellGrid::at` is true for the last two.
inline constexpr std::uint8_t kCellOutside = 0, kCellInside = 1, kCellPartial = 2;

// Per voxel of a grid of `voxels` (x fastest): 1 when a cell of `region` holding it is not
// outside the region, so that every voxel a sample inside the region reads is set.
inline std::vector<std::uint8_t> voxelsOfCells(const CellGrid& region, const Dims& voxels) {
  std::vector<std::uint8_t> out(voxels.count(), 0);
  std::size_t o[8];
  for (int k = 0; k < region.cells.z; ++k)
    for (int j = 0; j < region.cells.y; ++j)
      for (int i = 0; i < region.cells.x; ++i) {
        if (!region.at(region.cells.linear(i, j, k))) continue;
        CellGrid::corners(voxels, i, j, k, o);
        for (const std::size_t v : o) out[v] = 1;
      }
  return out;
}

}  // namespace tvcast
