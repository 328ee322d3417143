#pragma once
#include <optional>

#include "classify/classifier.h"
#include "core/box.h"
#include "core/sequence.h"
#include "trl/cell_grid.h"
#include "trl/trl.h"

namespace tvcast {

// What one pass over a sequence's frames tells the space-leaping methods.
struct TemporalSummary {
  // Index-space box of the samples that can touch a voxel non-empty at some frame (SL1),
  // within the grid box; nullopt when every voxel is empty at every frame.
  std::optional<Box> nonEmptyBox;
  // Cells whose value range may contribute at some frame (for BF-SL2's per-view pre-pass).
  CellGrid relevantCells;

  // relevance: nullptr skips the cell grid. `threads` (0: all cores) share the planes; the
  // summary is the same for any number.
  static TemporalSummary scan(const Sequence& seq, double emptyThreshold, const Classifier* relevance, int threads = 0);
  // SL1's box alone (no cell grid), from the TRL of a sequence built without a region: its encoder
  // kept the box of the voxels whose decoded value is non-empty at some frame, and without a region
  // a voxel's decoded value is empty exactly when its raw value is (docs/exactness.md §6), so this
  // is scan's box of the decoded and of the raw frames, with no pass over them. (A region's TRL
  // leaves the voxels outside it out of its box: scan those.)
  static TemporalSummary ofTrl(const Trl& trl);
};

// Per-cell minimum and maximum of a volume's voxels (the 8 corners of each cell).
void cellRanges(const Volume& v, std::vector<float>& cmin, std::vector<float>& cmax);

}  // namespace tvcast
