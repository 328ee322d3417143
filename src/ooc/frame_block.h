#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "classify/classifier.h"
#include "core/dims.h"
#include "trl/cell_activity.h"
#include "trl/cell_grid.h"
#include "trl/trl.h"

namespace tvcast {

// A block of a time-varying modality at one frame of its span, as frame-to-frame out-of-core
// rendering reads it (the paper's section 6, docs/out-of-core.md: "only the current codes of the voxels are read
// from disk at a given frame"). The store keeps per block
// - a base, read once while the block stays resident: the values at the span's first frame (the
//   only value of every voxel that does not change in the span), which voxels change, per cell
//   its last active frame and whether it has relevant changes, the region mask, and which cells
//   change relevantly at the span's first frame from the previous span's last (changedCells);
// - per span frame t a slice: the values at t of the changing voxels, the first relevant change
//   after t of each cell that has relevant changes, and which cells are active at some frame >= t.
// A slice holds the whole current state, not a difference: any slice applies to any base.
//
// The cell activity is the store's own, built for coarseClassifier(), which ignores opacity: a cell
// it calls inactive has every interpolated value empty or unselected, so it is inactive under any
// opacity, and its relevant changes include those under any opacity. The prediction is therefore
// exact (if conservative) for any transfer function with the store's empty threshold and selection.
class FrameBlock {
 public:
  // The payloads the store writes; `trl` and `activity` with their cursors at frame 0 (base) or
  // at the slice's frame t. `regionCells`: per block cell its state in the region (kCellOutside
  // ...), empty without a region.
  static std::vector<std::uint8_t> basePayload(const Trl& trl, const CellActivity& activity,
                                               const std::vector<std::uint8_t>& regionCells,
                                               const std::vector<std::uint64_t>& changedAtStart);
  // Bit per cell of a grid of `voxels` whose values go from `before` to `now` (x fastest, typed as
  // `type`) with a changed corner, or with `stencil` = 1 a changed voxel of the 4 x 4 x 4 around
  // it (CellActivity::build): the change is relevant unless the cell is inactive (classifier,
  // region) at both. Empty when no cell changes relevantly.
  static std::vector<std::uint64_t> changedCells(const void* before, const void* now, const Dims& voxels,
                                                 VoxelType type, const Classifier& classifier,
                                                 const CellGrid* region, int stencil = 0);
  static std::vector<std::uint8_t> slicePayload(const Trl& trl, const CellActivity& activity);

  // The block from its base payload, at no frame yet; std::runtime_error saying what does not fit.
  static std::shared_ptr<FrameBlock> fromBase(std::span<const std::uint8_t> base, const Dims& voxels, VoxelType type,
                                              int spanFrames, bool region);
  // Moves the block to span frame t with t's slice; std::runtime_error when it does not fit.
  void applySlice(int t, std::span<const std::uint8_t> slice);

  int frame() const { return activity_.cursor; }  // -1 before the first slice
  const void* data() const { return values_.data(); }
  const Dims& dims() const { return dims_; }
  VoxelType type() const { return type_; }
  // Valid for the casters' cursor queries (live, stateOf); not to be seeked.
  const CellActivity& activity() const { return activity_; }
  const CellGrid* region() const { return region_.get(); }
  // Some cell is active at a frame >= frame().
  bool anyLive() const { return anyLive_; }
  // Bit per cell: a relevant change at the span's first frame from the previous span's last
  // (empty for a span without a previous one, or without such changes).
  const std::vector<std::uint64_t>& changedAtStart() const { return changedAtStart_; }
  std::size_t bytes() const;

 private:
  Dims dims_;
  VoxelType type_ = VoxelType::UInt8;
  std::vector<std::uint8_t> values_;      // per voxel at frame(), x fastest
  std::vector<std::uint64_t> changing_;   // bit per voxel: it changes in the span
  std::size_t changingCount_ = 0, eventCells_ = 0;
  CellActivity activity_;                 // cells, frames, cursor, state, the bits and ranks they need
  std::shared_ptr<const CellGrid> region_;
  std::vector<std::uint64_t> changedAtStart_;
  bool anyLive_ = false;
};

// The classifier the store builds its cell activity for: the transfer function's empty threshold
// and selection, and opacity 1 for every value.
Classifier coarseClassifier(const TransferFunction& tf, ValueRange domain, VoxelType type);

}  // namespace tvcast
