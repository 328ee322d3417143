#pragma once
#include <cstdint>
#include <optional>
#include <vector>

#include "classify/classifier.h"
#include "core/box.h"
#include "render/active_brick_sums.h"
#include "render/brick_grid.h"
#include "render/scene_sampler.h"
#include "trl/cell_grid.h"

namespace tvcast {

// The bricks (BrickGrid::kSize^3 interpolation cells) of one modality that are active at one
// frame, for a brute-force cast of that frame that leaps the others. A brick is active when it has
// a cell not outside the region and the value range of its voxels at that frame (a superset of
// every cell's range) may contribute (Classifier::mayContribute): in any other brick every sample
// is exactly zero at that frame (docs/exactness.md §12). The grid's lastActive is 0 for the active
// bricks and -1 for the others; trim() leaves the others out of a ray's samples.
class FrameBricks {
 public:
  // voxels: the modality's grid; region: its cells (kCellOutside ...) or nullptr.
  FrameBricks(const Dims& voxels, const CellGrid* region);
  // The bricks of `frame` (the voxels of one frame, of the grid given above) under `classifier`,
  // on `threads` threads (0: all cores); the same for any number.
  const BrickGrid& build(const VolumeView& frame, const Classifier& classifier, int threads);
  const BrickGrid& grid() const { return grid_; }
  // The samples of r from the first to the last that may lie in a brick active at the last build's
  // frame (ActiveBrickSums::trim); those left out are zero at that frame.
  SampleRange trim(const IndexRay& ray, SampleRange r) const { return sums_.trim(ray, r); }
  // Index space: a box holding every sample position whose cell lies in a brick active at the
  // last build's frame, with half a voxel of margin (nullopt: no brick is active).
  const std::optional<Box>& activeBox() const { return activeBox_; }

 private:
  void setActiveBox();

  Dims voxels_;
  std::vector<std::uint8_t> inRegion_;  // per brick: some cell not outside the region; empty: no region
  BrickGrid grid_;
  ActiveBrickSums sums_;  // of grid_'s active bricks
  std::optional<Box> activeBox_;
};

}  // namespace tvcast
