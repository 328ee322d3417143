#pragma once
#include <cstdint>
#include <vector>

#include "caster.h"
#include "cell_activity.h"

namespace tvcast {

// Bricks of kSize^3 interpolation cells with the last frame any of their cells is active: a plain
// grid (as pbrt's majorant grid) for leaping over regions never relevant again.
struct BrickGrid {
  static constexpr int kSize = 8;
  Dims bricks;
  Dims cells;
  std::vector<std::int32_t> lastActive;  // per brick: max over its cells; -1: never active

  static BrickGrid build(const CellActivity& activity);

  std::size_t brickOf(const CellPosition& c) const {
    return bricks.linear(c.i / kSize, c.j / kSize, c.k / kSize);
  }
  // A sample k located in brick `b`, inactive from the current frame on: the next sample that may lie
  // outside the brick, > k. Samples in between lie inside it, with a margin for the float positions.
  int leap(const IndexRay& ray, const CellPosition& c, int k) const;
};

}  // namespace tvcast
