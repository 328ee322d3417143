#include "render/frame_bricks.h"

#include <algorithm>
#include <climits>

#include "core/parallel.h"

namespace tvcast {

namespace {

constexpr int kSize = BrickGrid::kSize;

// Brick b's voxels along an axis of n voxels: the corners of its cells, kSize * b .. kSize * b + kSize
// (clamped to the grid; an axis of one voxel has one cell, on voxel 0).
void brickVoxels(int b, int n, int& lo, int& hi) {
  lo = std::min(b * kSize, n - 1);
  hi = std::min(b * kSize + kSize, n - 1);
}

// Per brick of plane bk: the range of its voxels, whether it may contribute. Each brick row's
// voxel rows are first reduced element by element (along y and z, over whole rows), then along x.
template <class T>
void classifyPlane(const T* v, const Dims& d, const Dims& bricks, int bk, const Classifier& c,
                   const std::vector<std::uint8_t>& inRegion, std::int32_t* lastActive) {
  int k0, k1;
  brickVoxels(bk, d.z, k0, k1);
  const std::size_t nx = std::size_t(d.x);
  std::vector<T> lo(nx), hi(nx);
  for (int bj = 0; bj < bricks.y; ++bj) {
    int j0, j1;
    brickVoxels(bj, d.y, j0, j1);
    const T* first = v + d.linear(0, j0, k0);
    std::copy(first, first + nx, lo.begin());
    std::copy(first, first + nx, hi.begin());
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j) {
        const T* row = v + d.linear(0, j, k);
        for (std::size_t i = 0; i < nx; ++i) {
          lo[i] = std::min(lo[i], row[i]);
          hi[i] = std::max(hi[i], row[i]);
        }
      }
    for (int bi = 0; bi < bricks.x; ++bi) {
      const std::size_t b = bricks.linear(bi, bj, bk);
      lastActive[b] = -1;
      if (!inRegion.empty() && !inRegion[b]) continue;
      int i0, i1;
      brickVoxels(bi, d.x, i0, i1);
      const T a = *std::min_element(lo.begin() + i0, lo.begin() + i1 + 1);
      const T z = *std::max_element(hi.begin() + i0, hi.begin() + i1 + 1);
      if (c.mayContribute(float(a), float(z))) lastActive[b] = 0;
    }
  }
}

}  // namespace

FrameBricks::FrameBricks(const Dims& voxels, const CellGrid* region) : voxels_(voxels) {
  const Dims cells = CellGrid::cellDims(voxels);
  grid_.bricks = BrickGrid::bricksOver(cells);
  grid_.lastActive.assign(grid_.bricks.count(), -1);
  if (!region) return;
  inRegion_.assign(grid_.bricks.count(), 0);
  for (int k = 0; k < cells.z; ++k)
    for (int j = 0; j < cells.y; ++j)
      for (int i = 0; i < cells.x; ++i)
        if (region->at(cells.linear(i, j, k))) inRegion_[grid_.bricks.linear(i / kSize, j / kSize, k / kSize)] = 1;
}

const BrickGrid& FrameBricks::build(const VolumeView& frame, const Classifier& classifier, int threads) {
  const Dims& d = voxels_;
  std::int32_t* last = grid_.lastActive.data();
  forEachIndex(grid_.bricks.z, threads, [&](int bk) {
    switch (frame.type) {
      case VoxelType::UInt8:
        classifyPlane(static_cast<const std::uint8_t*>(frame.data), d, grid_.bricks, bk, classifier, inRegion_, last);
        break;
      case VoxelType::UInt16:
        classifyPlane(static_cast<const std::uint16_t*>(frame.data), d, grid_.bricks, bk, classifier, inRegion_, last);
        break;
      case VoxelType::Float32:
        classifyPlane(static_cast<const float*>(frame.data), d, grid_.bricks, bk, classifier, inRegion_, last);
        break;
    }
  });
  sums_.build(grid_, 0, threads);
  setActiveBox();
  return grid_;
}

void FrameBricks::setActiveBox() {
  const Dims& b = grid_.bricks;
  glm::ivec3 lo(INT_MAX), hi(INT_MIN);
  for (int k = 0; k < b.z; ++k)
    for (int j = 0; j < b.y; ++j)
      for (int i = 0; i < b.x; ++i)
        if (grid_.lastActive[b.linear(i, j, k)] >= 0) {
          lo = glm::min(lo, glm::ivec3(i, j, k));
          hi = glm::max(hi, glm::ivec3(i, j, k));
        }
  activeBox_.reset();
  if (lo.x > hi.x) return;
  // Brick b holds cells kSize * b .. kSize * b + kSize - 1, whose samples lie at positions
  // kSize * b .. kSize * b + kSize; the edge bricks also hold the positions that clamp onto them.
  const int n[3] = {voxels_.x, voxels_.y, voxels_.z}, nb[3] = {b.x, b.y, b.z};
  Box box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = lo[a] == 0 ? -0.5 : double(lo[a] * kSize) - 0.5;
    box.hi[a] = hi[a] == nb[a] - 1 ? double(n[a]) - 0.5 : double((hi[a] + 1) * kSize) + 0.5;
  }
  activeBox_ = box;
}

}  // namespace tvcast
