#pragma once
#include <algorithm>
#include <bit>
#include <climits>
#include <cstddef>

#include "render/brick_grid.h"
#include "render/ray_intervals.h"
#include "render/sample_kernel.h"
#include "render/scene_sampler.h"
#include "trl/cell_activity.h"

namespace tvcast {

// Sample k lies in a cell of modality ms that is not live (cell position cp): the next sample that
// may matter for the modality, past a cube of bricks inactive from `frame` on when the cube reaches
// at least one brick beyond the sample's own (shorter leaps cost more than the samples they pass,
// visited a batch at a time), else k + 1.
inline int brickLeap(const ModalitySampler& ms, const IndexRay& ray, const CellPosition& cp, int k, int frame) {
  if (!ms.bricks) return k + 1;
  const BrickGrid& g = *ms.bricks;
  const std::size_t b = g.brickOf(cp);
  if (g.lastActive[b] >= frame || g.emptyRadius[b] < 2) return k + 1;
  return g.leap(ray, cp, k, g.emptyRadius[b]);
}

// The cells of the samples an interval's visit is at, per modality, a kernel batch at a time
// (cellBatch over each activity's live bits, the cursor at `frame`): the TRL-based casters locate
// their samples and test their cells' live bits kBatchSamples at once, pass the samples whose
// cells are live in no modality (exactly zero from `frame` on) and visit the others one by one.
template <int Slots>
class IntervalCells {
 public:
  IntervalCells(const SceneSampler& scene, const SceneRay& ray, const RayInterval& iv, int n)
      : scene_(scene), ray_(ray), iv_(iv), n_(n) {}

  // Entry of sample k (k <= iv.samples.k1) in the batches; they are taken again from k on when k
  // is not among the samples they hold (samples visited ascending).
  int at(int k) {
    if (k < c0_ || k >= c1_) {
      c0_ = k;
      c1_ = k + std::min(kBatchSamples, iv_.samples.k1 - k + 1);
      any_ = 0;
      for (int m = 0; m < n_; ++m)
        if ((iv_.modalities >> m) & 1u) {
          const ModalitySampler& ms = scene_.modality[m];
          cellBatch(ms.volume.dims, ms.activity->liveBits.data(), ray_.modality[m], c0_, c1_ - c0_, cells_[m]);
          any_ |= cells_[m].set;
        }
    }
    return k - c0_;
  }
  const CellBatch& cells(int m) const { return cells_[m]; }
  // Whether entry i's cell is live in modality m / in some modality of the interval.
  bool live(int m, int i) const { return (cells_[m].set >> i) & 1u; }
  bool anyLive(int i) const { return (any_ >> i) & 1u; }
  // Sample k, entry i, is live in no modality: the next sample that may be, past the batch's
  // samples live in none and, beyond the batch, as far as every modality's brick leap reaches.
  int pastZeros(int k, int i, int frame) const {
    if (const std::uint32_t rest = any_ >> i) return k + std::countr_zero(rest);
    int leap = INT_MAX;
    for (int m = 0; m < n_; ++m)
      if ((iv_.modalities >> m) & 1u)
        leap = std::min(leap, brickLeap(scene_.modality[m], ray_.modality[m], cells_[m].position(i), k, frame));
    return std::max(c1_, leap);
  }

 private:
  const SceneSampler& scene_;
  const SceneRay& ray_;
  const RayInterval& iv_;
  const int n_;
  CellBatch cells_[Slots];
  int c0_ = 0, c1_ = 0;   // the samples [c0_, c1_) the batches hold
  std::uint32_t any_ = 0;  // bit i: entry i is live in some modality of the interval
};

// Modality m's part of sample k, entry i of `cells`, whose cell is live (active at some frame >=
// the cursor frame): the cell, or -1 when the sample is outside the modality's region (zero at
// every frame).
inline std::ptrdiff_t liveCell(const ModalitySampler& ms, const IndexRay& ray, const CellBatch& cells, int i, int k) {
  const std::size_t cell =
      cells.cell[i] >= 0 ? std::size_t(cells.cell[i]) : cellIndex(ms.activity->cells, cells.position(i));
  return ms.region && cutByRegion(ms.region, ms.sampleRegion, cell, ray.position(k)) ? -1 : std::ptrdiff_t(cell);
}

}  // namespace tvcast
