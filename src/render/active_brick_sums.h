#pragma once
#include <cstdint>

#include "core/summed_volume.h"
#include "render/brick_grid.h"
#include "render/index_ray.h"

namespace tvcast {

// How many bricks of a BrickGrid are active at one frame in any box of bricks, in constant time: a
// summed-volume table (Crow 1984) over the bricks. Trimming a ray's samples with it asks boxes that
// hold runs of samples, a few loads per run, with no walk over the bricks the ray passes.
class ActiveBrickSums {
 public:
  // The bricks with lastActive >= frame count as active; on `threads` threads (0: all cores), the
  // same table for any number.
  void build(const BrickGrid& grid, int frame, int threads);
  // Active bricks in bricks lo..hi (inclusive, brick coordinates, clamped to the grid by the caller).
  std::uint64_t count(const int lo[3], const int hi[3]) const { return sums_.count(lo, hi); }
  // The samples of r from the first to the last that may lie in an active brick (empty: none);
  // every sample left out, at its float position IndexRay::position, lies in an inactive brick.
  SampleRange trim(const IndexRay& ray, SampleRange r) const;

 private:
  // Whether samples ka..kb (either order) may lie in an active brick: the box of their double
  // positions, widened by delta for the float ones, meets one.
  bool mayMeetActive(const IndexRay& ray, int ka, int kb, double delta) const;

  SummedVolume sums_;  // of the active bricks, over the grid's bricks
};

}  // namespace tvcast
