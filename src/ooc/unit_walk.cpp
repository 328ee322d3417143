#include "ooc/unit_walk.h"

#include <algorithm>
#include <bit>
#include <climits>
#include <limits>

#include "core/parallel.h"

namespace tvcast {

namespace {

// One present modality's sample in the probe: false when its cell changed at the span's start
// (the probe then ends); else its next change and active span into st when its cell is live.
bool probeSample(const UnitModality& um, int m, std::size_t cell, const IndexRay& ray, int k, WalkState& st) {
  if (um.region && cutByRegion(um.region, um.sampleRegion, cell, ray.position(k))) return true;  // zero at every frame
  if (um.changed && ((um.changed[cell >> 6] >> (cell & 63)) & 1u)) {
    st.changed = st.done = true;
    return false;
  }
  if (!um.activity->live(cell)) return true;
  const CellActivity::State cs = um.activity->stateOf(cell);
  st.next = std::min(st.next, um.activity->nextOf(cell, cs));
  if (CellActivity::activeFrom(cs, 1)) {
    if (st.firstActive[m] == INT_MAX) st.firstActive[m] = k;
    st.lastActive[m] = k;
  }
  return true;
}

// Samples k0 .. k1 - 1 of a run (unit_run.h) probed as one by one, their cells located with their
// live bits by the kernel, kBatchSamples at a time, and their bits of change read at those cells;
// a sample with neither bit in any modality is passed over (one by one it changes nothing). False
// when the probe ends.
bool probeRun(const UnitModality* u, int n, const SceneRay& ray, ModalityMask taken, int k0, int k1, WalkState& st) {
  CellBatch cells[kMaxModalities];
  for (int k = k0; k < k1; k += kBatchSamples) {
    const int count = std::min(kBatchSamples, k1 - k);
    std::uint32_t any = liveCellBatches(u, n, ray, taken, k, count, cells);
    for (int m = 0; m < n; ++m) {
      const std::uint64_t* changed = u[m].changed;
      if (!((taken >> m) & 1u) || !changed) continue;
      for (int i = 0; i < count; ++i) {
        const std::uint32_t c = std::uint32_t(cells[m].cell[i]);
        any |= std::uint32_t((changed[c >> 6] >> (c & 63)) & 1u) << i;
      }
    }
    for (; any; any &= any - 1) {
      const int i = std::countr_zero(any);
      for (int m = 0; m < n; ++m)
        if (((taken >> m) & 1u) && !probeSample(u[m], m, std::size_t(cells[m].cell[i]), ray.modality[m], k + i, st))
          return false;
    }
  }
  st.k = k1;
  return true;
}

}  // namespace

void probe(const UnitModality* u, int n, const SceneRay& ray, const SampleRange* ranges, WalkState& st) {
  int oneByOne = -1;  // as in walk
  int exits[kMaxModalities];
  std::fill_n(exits, n, INT_MIN);
  for (;;) {
    ModalityMask present;
    CellPosition cp[kMaxModalities];
    const SampleAt at = locateSample(u, n, ray, ranges, st.k, present, cp);
    if (at == SampleAt::kDone || st.k > st.stop) {
      st.done = true;
      return;
    }
    if (at == SampleAt::kOutside) return;
    const int k = st.k;
    bool leap = true;
    for (int m = 0; m < n; ++m) {
      if (!((present >> m) & 1u)) continue;
      const UnitModality& um = u[m];
      if (um.empty && um.changedAny) {  // an empty block with a change: conservatively changed
        st.changed = st.done = true;
        return;
      }
      leap = leap && !um.changedAny && (um.empty || um.dead);
    }
    if (leap) {
      st.k = leapTarget(u, n, ray, ranges, present, k, exits);
      continue;
    }
    // A run up to the probe's last sample (st.stop) a batch at a time, as walk's.
    const int last = st.stop == INT_MAX ? INT_MAX : st.stop + 1;  // past the last sample probed
    if (const int to = batchedRunEnd(u, n, ray, ranges, present, k, last, exits, oneByOne); to >= 0) {
      if (!probeRun(u, n, ray, takenModalities(u, n, present), k, to, st)) return;
      continue;
    }
    for (int m = 0; m < n; ++m) {
      if (!((present >> m) & 1u) || u[m].empty) continue;
      if (!probeSample(u[m], m, cellIndex(u[m].cells, cp[m]), ray.modality[m], k, st)) return;
    }
    st.k = k + 1;
  }
}

void loadUnit(BlockCache& cache, const std::vector<StoredModality>& mods, const std::vector<Classifier>& classifiers,
              const std::unique_ptr<SampleShader>* shaders, const std::shared_ptr<const SampleRegion>* regions, const BlockUnit& u, int n, const int* modalitySpan, int frames, bool withActivity,
              const bool* fromSlices, int sliceFrame, const bool* copies, UnitBlocks& ub,
              std::int64_t& emptyBlocks) {
  for (int m = 0; m < n; ++m) {
    UnitModality& um = ub.mod[m];
    um.status = u.leaf[m];
    if (um.status < 0) continue;
    const StoredModality& sm = mods[std::size_t(m)];
    const BlockInfo& bi = sm.spans[std::size_t(modalitySpan[m])].blocks[std::size_t(u.leaf[m])];
    um.grid = sm.layout.dims;
    um.lo = bi.lo;
    um.hi = bi.hi;
    um.origin = bi.origin(sm.halo);
    const Dims gc = CellGrid::cellDims(um.grid);
    const int gn[3] = {gc.x, gc.y, gc.z};
    for (int a = 0; a < 3; ++a) {
      um.boxLo[a] = bi.lo[a] <= 0 ? -std::numeric_limits<double>::infinity() : double(bi.lo[a]);
      um.boxHi[a] = bi.hi[a] >= gn[a] ? std::numeric_limits<double>::infinity() : double(bi.hi[a]);
    }
    um.changedAny = bi.changedAtStart;
    if (!bi.nonEmpty) {
      um.empty = true;
      ++emptyBlocks;
      continue;
    }
    um.classifier = &classifiers[std::size_t(m)];
    um.shader = shaders[m].get();
    um.litFromBlock = um.shader && sm.frames > 1;
    um.sampleRegion = regions[m].get();
    if (sliceFrame >= 0 && fromSlices[m]) {
      auto fb = copies && copies[m] ? cache.getFrameCopy(m, modalitySpan[m], u.leaf[m], sliceFrame)
                                    : cache.getFrame(m, modalitySpan[m], u.leaf[m], sliceFrame);
      um.type = fb->type();
      um.voxels = fb->dims();
      um.cells = CellGrid::cellDims(um.voxels);
      um.region = fb->region();
      um.changed = fb->changedAtStart().empty() ? nullptr : fb->changedAtStart().data();
      holdFrame(ub, m, std::move(fb));
      continue;
    }
    auto rb = cache.get(m, modalitySpan[m], u.leaf[m], frames, classifiers[std::size_t(m)], withActivity);
    um.type = rb->block.trl.type();
    um.voxels = rb->block.trl.dims();
    um.cells = CellGrid::cellDims(um.voxels);
    um.activity = &rb->activity;
    um.region = rb->region.get();
    ub.held[m] = std::move(rb);
  }
}

void seekUnit(BlockCache& cache, UnitBlocks& ub, const BlockUnit& u, int n, const int* modalitySpan, int t,
              const bool* copies) {
  for (int m = 0; m < n; ++m)
    if (ub.held[m]) {
      ub.held[m]->seek(t);
      ub.mod[m].data = ub.held[m]->block.trl.currentData();
      ub.mod[m].dead = ub.mod[m].activity && noCellLive(*ub.mod[m].activity);
    } else if (ub.frameHeld[m] && ub.frameHeld[m]->frame() != t) {
      holdFrame(ub, m, copies && copies[m] ? cache.getFrameCopy(m, modalitySpan[m], u.leaf[m], t)
                                           : cache.getFrame(m, modalitySpan[m], u.leaf[m], t));
    }
}

void holdFrame(UnitBlocks& ub, int m, std::shared_ptr<FrameBlock> fb) {
  ub.mod[m].data = fb->data();
  ub.mod[m].activity = &fb->activity();
  ub.mod[m].dead = !fb->anyLive();
  ub.frameHeld[m] = std::move(fb);
}

void forEachTileIn(int x0, int y0, int x1, int y1, int tile, int threads, const std::function<void(int, int, int, int)>& fn) {
  if (x1 <= x0 || y1 <= y0) return;
  // Small footprints run on this thread: starting workers would cost more than they save.
  if (std::int64_t(x1 - x0) * (y1 - y0) < 1024) threads = 1;
  forEachTile(x1 - x0, y1 - y0, tile, threads,
              [&](int a0, int b0, int a1, int b1) { fn(x0 + a0, y0 + b0, x0 + a1, y0 + b1); });
}

}  // namespace tvcast
