#pragma once
#include <algorithm>
#include <cstddef>

#include "render/brick_grid.h"
#include "render/scene_sampler.h"
#include "trl/cell_activity.h"

namespace tvcast {

// One modality's part of sample k in the TRL-based casters: locates the sample in the modality's
// index space (cp) and returns its cell when the cell is active at some frame >= `frame` and the
// sample is inside the modality's region; else -1, and the sample is exactly zero for this
// modality from `frame` on. `leapTo` is lowered to the
// next sample that may matter for this modality: past a brick cube inactive from `frame` on, or
// k + 1.
inline std::ptrdiff_t visitModality(const ModalitySampler& ms, const IndexRay& ray, int k, int frame,
                                    CellPosition& cp, int& leapTo) {
  const glm::vec3 p = ray.position(k);
  cp = locate(ms.volume.dims, p);
  const CellActivity& act = *ms.activity;
  const std::size_t cell = cellIndex(act.cells, cp);
  // A live cell's brick is live too (the cursor is at `frame`): the brick is looked at only for
  // the samples it may let the ray leap.
  if (act.live(cell)) {
    leapTo = k + 1;
    return cutByRegion(ms.region, ms.sampleRegion, cell, p) ? -1 : std::ptrdiff_t(cell);
  }
  if (ms.bricks) {
    const int skip = ms.bricks->skipFrom(ray, cp, k, frame);
    if (skip >= 0) {
      leapTo = std::min(leapTo, skip);
      return -1;
    }
  }
  leapTo = k + 1;
  return -1;  // zero now and at every later frame
}

}  // namespace tvcast
