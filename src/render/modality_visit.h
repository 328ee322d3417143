#pragma once
#include <algorithm>
#include <cstddef>

#include "render/brick_grid.h"
#include "render/ray_intervals.h"
#include "render/sample_kernel.h"
#include "render/scene_sampler.h"
#include "trl/cell_activity.h"

namespace tvcast {

// The cells of the samples an interval's visit is at, per modality, a kernel batch at a time
// (cellBatch over each activity's live bits): the TRL-based casters locate their samples and
// test their cells' live bits kBatchSamples at once, then visit them one by one.
template <int Slots>
class IntervalCells {
 public:
  // Entry of sample k (of interval iv, k <= iv.samples.k1) in cells(m); the batches are taken
  // again from k on when k is not among the samples they hold (samples visited ascending).
  int at(const SceneSampler& scene, const SceneRay& ray, const RayInterval& iv, int n, int k) {
    if (k < c0_ || k >= c1_) {
      c0_ = k;
      c1_ = k + std::min(kBatchSamples, iv.samples.k1 - k + 1);
      for (int m = 0; m < n; ++m)
        if ((iv.modalities >> m) & 1u) {
          const ModalitySampler& ms = scene.modality[m];
          cellBatch(ms.volume.dims, ms.activity->liveBits.data(), ray.modality[m], c0_, c1_ - c0_, cells_[m]);
        }
    }
    return k - c0_;
  }
  const CellBatch& cells(int m) const { return cells_[m]; }

 private:
  CellBatch cells_[Slots];
  int c0_ = 0, c1_ = 0;  // the samples [c0_, c1_) the batches hold
};

// One modality's part of sample k, entry i of `cells`, in the TRL-based casters: returns the
// sample's cell when the cell is active at some frame >= `frame` and the sample is inside the
// modality's region; else -1, and the sample is exactly zero for this modality from `frame` on.
// `leapTo` is lowered to the next sample that may matter for this modality: past a cube of
// bricks inactive from `frame` on when the cube reaches at least one brick beyond the sample's
// own (shorter leaps cost more than the samples they pass, visited a batch at a time), or k + 1.
inline std::ptrdiff_t visitModality(const ModalitySampler& ms, const IndexRay& ray, const CellBatch& cells, int i,
                                    int k, int frame, int& leapTo) {
  if ((cells.set >> i) & 1u) {
    leapTo = k + 1;
    const std::size_t cell =
        cells.cell[i] >= 0 ? std::size_t(cells.cell[i]) : cellIndex(ms.activity->cells, cells.position(i));
    return ms.region && cutByRegion(ms.region, ms.sampleRegion, cell, ray.position(k)) ? -1 : std::ptrdiff_t(cell);
  }
  // A live cell's brick is live too (the cursor is at `frame`): the brick is looked at only for
  // the samples it may let the ray leap.
  if (ms.bricks) {
    const CellPosition cp = cells.position(i);
    const BrickGrid& g = *ms.bricks;
    const std::size_t b = g.brickOf(cp);
    if (g.lastActive[b] < frame && g.emptyRadius[b] >= 2) {
      leapTo = std::min(leapTo, g.leap(ray, cp, k, g.emptyRadius[b]));
      return -1;
    }
  }
  leapTo = k + 1;
  return -1;  // zero now and at every later frame
}

}  // namespace tvcast
