#pragma once
#include <cstdint>
#include <vector>

#include "core/large_allocator.h"
#include "render/index_ray.h"
#include "render/sampler.h"
#include "trl/cell_activity.h"

namespace tvcast {

// Bricks of kSize^3 interpolation cells: a plain grid (as pbrt's majorant grid) for leaping over
// regions that are not relevant. Per brick the last frame any of its cells is active, and the
// Chebyshev distance in bricks to the nearest brick that is ever active (0 for those), so a ray in
// a never-active brick can leap over the whole empty cube of bricks around it.
struct BrickGrid {
  static constexpr int kSize = 4;
  Dims bricks;
  LargeVector<std::int32_t> lastActive;  // per brick: max over its cells; -1: never active
  LargeVector<std::uint8_t> emptyRadius;  // per brick: distance to the nearest ever-active brick, <= 255

  // On `threads` threads (0: all cores); the same grid for any number.
  static BrickGrid build(const CellActivity& activity, int threads = 0);
  // The bricks over a grid of `cells` interpolation cells (the last ones partly outside it).
  static Dims bricksOver(const Dims& cells) {
    return {(cells.x + kSize - 1) / kSize, (cells.y + kSize - 1) / kSize, (cells.z + kSize - 1) / kSize};
  }
  // emptyRadius from lastActive (bricks and lastActive set).
  void setRadii();

  std::size_t brickOf(const CellPosition& c) const {
    return bricks.linear(c.i / kSize, c.j / kSize, c.k / kSize);
  }
  // Sample k lies in a brick whose cube of bricks within radius-1 (radius >= 1) is inactive from
  // the current frame on: the next sample that may lie outside that cube, > k. The samples in
  // between lie inside it, with a margin for the float positions.
  int leap(const IndexRay& ray, const CellPosition& c, int k, int radius) const;
};

// Sample k lies in the index-space region lo..hi (per axis, -inf / inf where it is open): the next
// sample that may lie outside it, > k. The samples in between lie inside it, with a margin for the
// float positions.
int leapOutOf(const IndexRay& ray, const double lo[3], const double hi[3], int k);

}  // namespace tvcast
