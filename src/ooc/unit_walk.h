#pragma once
#include <climits>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "ooc/block_cache.h"
#include "ooc/block_store.h"
#include "ooc/unit_modality.h"
#include "ooc/unit_run.h"
#include "render/brick_grid.h"
#include "render/compositing.h"
#include "render/frame_stats.h"
#include "render/render_settings.h"
#include "render/scene_sampler.h"
#include "trl/cell_activity.h"

namespace tvcast {

// How the out-of-core methods walk a ray through a unit of blocks (docs/out-of-core.md, "Reading
// under a budget"): the samples of the ray whose cells lie in the unit's blocks, front to back,
// from the colour accumulated in front of the unit.

// Where the ray's next sample stands in a unit, from sample k on: moved to the next sample that
// some modality's range holds (kDone when there is none), then kOutside when it lies outside the
// unit, else kIn with the cell positions of the modalities present (`present`) in their blocks.
enum class SampleAt { kIn, kDone, kOutside };
inline SampleAt locateSample(const UnitModality* u, int n, const SceneRay& ray, const SampleRange* ranges, int& k,
                      ModalityMask& present, CellPosition* cp) {
  for (;;) {
    present = 0;
    int nextStart = INT_MAX;
    for (int m = 0; m < n; ++m) {
      const SampleRange& r = ranges[m];
      if (r.empty()) continue;
      if (k < r.k0) nextStart = std::min(nextStart, r.k0);
      else if (k <= r.k1) present |= ModalityMask(1u << m);
    }
    if (present) break;
    if (nextStart == INT_MAX) return SampleAt::kDone;
    k = nextStart;
  }
  for (int m = 0; m < n; ++m) {
    const UnitModality& um = u[m];
    if (!((present >> m) & 1u)) {
      const bool before = ranges[m].empty() || k < ranges[m].k0;
      if (um.status != (before ? kBeforeBlock : kAfterBlock)) return SampleAt::kOutside;
      continue;
    }
    if (um.status < 0) return SampleAt::kOutside;
    CellPosition c = locate(um.grid, ray.modality[m].position(k));
    if (c.i < um.lo.x || c.i >= um.hi.x || c.j < um.lo.y || c.j >= um.hi.y || c.k < um.lo.z || c.k >= um.hi.z)
      return SampleAt::kOutside;
    c.i -= um.origin.x;
    c.j -= um.origin.y;
    c.k -= um.origin.z;
    cp[m] = c;
  }
  return SampleAt::kIn;
}

// From sample k, whose present modalities' samples are all zero while each stays in its block:
// the next sample where one of them may leave its block or a modality's range starts or ends.
// With `exits` (per modality, INT_MIN: unknown), each present modality's block exit is kept there
// for later calls on the same ray in the same unit: leapOutOf's bound from sample k still holds
// from any sample before it (the samples in between lie in the block), so it is asked once.
inline int leapTarget(const UnitModality* u, int n, const SceneRay& ray, const SampleRange* ranges,
                      ModalityMask present, int k, int* exits = nullptr) {
  int to = INT_MAX;
  for (int m = 0; m < n; ++m) {
    const SampleRange& r = ranges[m];
    if ((present >> m) & 1u) {
      int exit;
      if (exits && k < exits[m]) {
        exit = exits[m];
      } else {
        exit = leapOutOf(ray.modality[m], u[m].boxLo, u[m].boxHi, k);
        if (exits) exits[m] = exit;
      }
      to = std::min(to, exit);
    }
    if (r.empty()) continue;
    if (r.k0 > k) to = std::min(to, r.k0);
    if (r.k1 >= k) to = std::min(to, r.k1 + 1);
  }
  return to;
}

// Runs shorter than this are taken one by one (the kernel's batches would be mostly empty lanes).
inline constexpr int kMinBatchedRun = 4;

// Where the run from sample k ends (unit_run.h: the samples up to where a present modality may
// leave its block or a range starts or ends, and before `last`) when it is long enough to take a
// batch at a time; else -1, and the samples before its end are taken one by one (oneByOne, kept by
// the caller across samples).
inline int batchedRunEnd(const UnitModality* u, int n, const SceneRay& ray, const SampleRange* ranges,
                         ModalityMask present, int k, int last, int* exits, int& oneByOne) {
  if (k < oneByOne || !runSamplable(u, n, present)) return -1;
  const int to = std::min(leapTarget(u, n, ray, ranges, present, k, exits), last);
  if (to - k >= kMinBatchedRun && to <= INT_MAX - SampleBatch::kCapacity) return to;
  oneByOne = to;
  return -1;
}

// Continues a ray over its samples in the unit, from st.k, onto st.acc (compositing.h; under MIP
// the modalities' maxima, which finishRayWith turns into the pixel). Stops at the first sample
// outside the unit (st.k is then that sample), at early termination or past the ray's last sample
// (st.done). With Predict (the TRL methods at span frame t), samples of cells inactive from t on
// are exactly zero and are not taken, and st.next takes the minimum of the samples' next relevant
// changes; otherwise (brute force) every sample inside its modality's region is taken. A region
// is tested at the sample's position in the full grid's index space, as in core. Runs of samples
// inside the present blocks are taken a batch at a time (unit_run.h), with the same results.
template <bool Predict>
void walk(const UnitModality* u, int n, FusionMode fusion, const SceneRay& ray, const SampleRange* ranges,
          const RenderSettings& settings, int t, WalkState& st) {
  const float maxA = settings.maxOpacity;
  const Interpolation interp = settings.interpolation;
  const bool mip = settings.compositing == Compositing::Mip;  // no early termination
  int oneByOne = -1;  // samples before it are taken one by one (their run is too short to batch)
  int exits[kMaxModalities];  // leapTarget's, per modality
  std::fill_n(exits, n, INT_MIN);
  for (;;) {
    ModalityMask present;
    CellPosition cp[kMaxModalities];
    const SampleAt at = locateSample(u, n, ray, ranges, st.k, present, cp);
    if (at == SampleAt::kDone) st.done = true;
    if (at != SampleAt::kIn) return;
    const int k = st.k;
    // Every present modality's block is empty, or inactive from t on: every sample until one of
    // them may leave its block (or a modality's range starts or ends) is zero. Leap there.
    bool leap = true;
    for (int m = 0; m < n && leap; ++m)
      if ((present >> m) & 1u) leap = u[m].empty || (Predict && u[m].dead);
    if (leap) {
      st.k = leapTarget(u, n, ray, ranges, present, k, exits);
      continue;
    }
    if (const int to = batchedRunEnd(u, n, ray, ranges, present, k, INT_MAX, exits, oneByOne); to >= 0) {
      const bool stop = Predict ? predictRun(u, n, fusion, ray, present, k, to, settings, t, st)
                                : plainRun(u, n, fusion, ray, present, k, to, settings, st);
      if (stop) return;
      continue;
    }
    Rgba s[kMaxModalities];
    ModalityMask active = 0;
    for (int m = 0; m < n; ++m) {
      if (!((present >> m) & 1u)) continue;
      const UnitModality& um = u[m];
      if (um.empty) continue;
      if constexpr (Predict) {
        const std::size_t cell = cellIndex(um.cells, cp[m]);
        if (!um.activity->live(cell)) continue;  // zero from t on
        if (um.region && cutByRegion(um.region, um.sampleRegion, cell, ray.modality[m].position(k))) continue;
        // Once the earliest change is t + 1, the first frame after t, no sample lowers it: without
        // active spans to keep, the cell's state is not read (docs/exactness.md §4).
        if (st.activeSpans || st.next > t + 1) {
          const CellActivity::State cs = um.activity->stateOf(cell);
          st.next = std::min(st.next, um.activity->nextOf(cell, cs));
          if (st.activeSpans && CellActivity::activeFrom(cs, t + 1)) {
            if (st.firstActive[m] == INT_MAX) st.firstActive[m] = k;
            st.lastActive[m] = k;
          }
        }
      } else {
        if (um.region && outsideRegion(um.region, um.sampleRegion, cellIndex(um.cells, cp[m]), ray.modality[m], k))
          continue;
      }
      const float v = sampleView(VolumeView{um.data, um.type, um.voxels}, cp[m], interp);
      if (mip) mipTakeClassified(st.acc, m, v, *um.classifier);
      else s[m] = litUnitSample(um, um.classifier->classify(v), cp[m], interp);
      active |= ModalityMask(1u << m);
      ++st.samples;
    }
    st.k = k + 1;
    if (!active || mip) continue;
    const Rgba f = n == 1 ? s[0] : fuseSamples(fusion, s, active);
    if (compositeSample(st.acc, f, maxA)) {
      st.done = true;
      st.stop = k;
      return;
    }
  }
}

// The sample a ray starts at: the first of any modality's range.
inline int startOf(const SampleRange* r, int n) {
  int k = INT_MAX;
  for (int m = 0; m < n; ++m)
    if (!r[m].empty()) k = std::min(k, r[m].k0);
  return k;
}

inline bool noSamples(const SampleRange* r, int n) { return startOf(r, n) == INT_MAX; }

// The walk's view of a unit's blocks (loaded through the cache; the caller moves their cursors).
struct UnitBlocks {
  UnitModality mod[kMaxModalities];
  std::shared_ptr<ResidentBlock> held[kMaxModalities];
  std::shared_ptr<FrameBlock> frameHeld[kMaxModalities];
};

// Reads the unit's blocks that hold a non-empty voxel (a block without one is never read: every
// sample in it is zero) and describes every block of the unit for the walk (per modality its
// classifier, shader and region: nullptr for none). With `sliceFrame` >= 0,
// the modalities flagged in `fromSlices` are read at that span frame from their frame files (as a
// copy per frame for those flagged in `copies`, nullptr: none).
void loadUnit(BlockCache& cache, const std::vector<StoredModality>& mods, const std::vector<Classifier>& classifiers,
              const std::unique_ptr<SampleShader>* shaders, const std::shared_ptr<const SampleRegion>* regions, const BlockUnit& u, int n, const int* modalitySpan, int frames, bool withActivity,
              const bool* fromSlices, int sliceFrame, const bool* copies, UnitBlocks& ub,
              std::int64_t& emptyBlocks);

// Makes modality m of the unit's view the frame block `fb` (a state of the unit's block).
void holdFrame(UnitBlocks& ub, int m, std::shared_ptr<FrameBlock> fb);

// Moves the unit's blocks to span frame t: a TRL block by its cursors, a frame block by reading
// its slice of t.
void seekUnit(BlockCache& cache, UnitBlocks& ub, const BlockUnit& u, int n, const int* modalitySpan, int t,
              const bool* copies = nullptr);

// Whether some pixel p of the unit's footprint has `pixel(p)`.
template <class Pixel>
bool anyPixelOf(const BlockUnit& u, int width, const Pixel& pixel) {
  for (int y = u.y0; y < u.y1; ++y)
    for (int x = u.x0; x < u.x1; ++x)
      if (pixel(std::size_t(y) * std::size_t(width) + std::size_t(x))) return true;
  return false;
}

// Whether a unit has work: a ray of its footprint that `pending(p)` (due, or not past its last
// sample) and `live(p)` (not opaque yet). Counts the skip in `stats` when it has none.
template <class Pending, class Live>
bool unitHasWork(const BlockUnit& u, int width, const Pending& pending, const Live& live,
                 FrameStats& stats) {
  bool anyPending = false;
  for (int y = u.y0; y < u.y1; ++y)
    for (int x = u.x0; x < u.x1; ++x) {
      const std::size_t p = std::size_t(y) * std::size_t(width) + std::size_t(x);
      if (!pending(p)) continue;
      anyPending = true;
      if (live(p)) return true;
    }
  ++(anyPending ? stats.blocksSkippedOpaque : stats.blocksSkippedUnchanged);
  return false;
}

// At a span's first frame (span frame 0), goes over a ray's samples in the unit from st.k through
// st.stop (its last composited sample at the previous span's last frame, INT_MAX: all) without
// sampling them. Stops with st.changed when a sample's cell changes relevantly at the span's start
// (the ray is then recast); otherwise takes st.next and the SL3 bounds as a cast at frame 0 would.
// The samples the previous cast composited up to st.stop are then unchanged, and so is the colour.
void probe(const UnitModality* u, int n, const SceneRay& ray, const SampleRange* ranges, WalkState& st);

// Runs fn(x0, y0, x1, y1) over the tiles of a pixel rectangle (a small one on this thread).
void forEachTileIn(int x0, int y0, int x1, int y1, int tile, int threads, const std::function<void(int, int, int, int)>& fn);

}  // namespace tvcast
