#pragma once
#include <algorithm>
#include <cstddef>

#include "brick_grid.h"
#include "caster.h"
#include "cell_activity.h"

namespace tvcast {

// One modality's part of sample k in the TRL-based casters: locates the sample in the modality's
// index space (cp) and returns its cell when the cell is active at some frame >= `frame`; else -1,
// and the sample is exactly zero for this modality from `frame` on. `leapTo` is lowered to the
// next sample that may matter for this modality: past a brick cube inactive from `frame` on, or
// k + 1.
inline std::ptrdiff_t visitModality(const ModalitySampler& ms, const IndexRay& ray, int k, int frame,
                                    CellPosition& cp, int& leapTo) {
  cp = locate(ms.volume.dims, ray.position(k));
  if (ms.bricks) {
    const int skip = ms.bricks->skipFrom(ray, cp, k, frame);
    if (skip >= 0) {
      leapTo = std::min(leapTo, skip);
      return -1;
    }
  }
  leapTo = k + 1;
  const CellActivity& act = *ms.activity;
  const std::size_t cell = cellIndex(act.cells, cp);
  if (!act.live(cell)) return -1;  // zero now and at every later frame (the cursor is at `frame`)
  return std::ptrdiff_t(cell);
}

}  // namespace tvcast
