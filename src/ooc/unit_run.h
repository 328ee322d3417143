#pragma once
#include <algorithm>
#include <bit>
#include <climits>

#include "ooc/unit_modality.h"
#include "render/compositing.h"
#include "render/render_settings.h"
#include "render/sample_kernel.h"
#include "render/scene_sampler.h"

namespace tvcast {

// A run of a ray's samples k0 .. k1 - 1 (k1 - k0 >= 1) that lie in every present modality's block
// and in the same modalities' ranges (leapTarget's bound: docs/out-of-core.md, "Samples a batch at
// a time"): the walk values and classifies them a batch at a time with the SIMD kernel
// (sampleBlockBatch, the scalar bits), then composites and predicts them one by one in ray order,
// as it takes samples one by one. Colours, counts, next changes and stops are the same.

// Whether the kernel can take the samples of the present modalities' blocks: each is empty (its
// samples are not taken) or the kernel can sample its voxels.
inline bool runSamplable(const UnitModality* u, int n, ModalityMask present) {
  for (int m = 0; m < n; ++m)
    if (((present >> m) & 1u) && !u[m].empty && !batchSamplable(u[m].voxels)) return false;
  return true;
}

// The present modalities whose samples the walk takes: those whose block is not empty.
inline ModalityMask takenModalities(const UnitModality* u, int n, ModalityMask present) {
  ModalityMask taken = 0;
  for (int m = 0; m < n; ++m)
    if (((present >> m) & 1u) && !u[m].empty) taken |= ModalityMask(1u << m);
  return taken;
}

// Modality m's classified sample s at block cell cp, lit as the walk lights it: a static
// modality from the full grid's normals at the cell's place in the grid, a time-varying one from
// the block's voxels.
inline Rgba litUnitSample(const UnitModality& um, const Rgba& s, const CellPosition& cp, Interpolation interp) {
  if (!um.shader || !(s.a > 0.0f)) return s;
  if (um.litFromBlock) return um.shader->apply(s, um.data, um.type, um.voxels, cp, interp);
  CellPosition g = cp;
  g.i += um.origin.x;
  g.j += um.origin.y;
  g.k += um.origin.z;
  return um.shader->apply(s, nullptr, um.type, um.grid, g, interp);
}

// Values and colours of modality m's samples b.sample(0 .. b.count) of `ray`.
inline void fillUnitBatch(const UnitModality& um, const IndexRay& ray, Interpolation interp, SampleBatch& b) {
  sampleBlockBatch(um.data, um.type, um.voxels, um.grid, um.origin, interp, um.classifier->table(), ray, b);
}

// Entry i of the batches of the modalities `taken` (b[m] modality m's) onto the walk's
// accumulator (under MIP the maxima); true when the ray terminates there. Counts the samples.
inline bool takeRunPoint(const UnitModality* u, int n, FusionMode fusion, const SampleBatch* b, const int* slot,
                         ModalityMask taken, const RenderSettings& settings, WalkState& st) {
  const bool mip = settings.compositing == Compositing::Mip;
  Rgba s[kMaxModalities];
  for (int m = 0; m < n; ++m) {
    if (!((taken >> m) & 1u)) continue;
    const int i = slot[m];
    if (mip) {
      if (b[m].a[i] > 0.0f) mipTake(st.acc, m, b[m].value[i]);
    } else {
      s[m] = litUnitSample(u[m], b[m].color(i), b[m].withCells ? b[m].cell(i) : CellPosition{}, settings.interpolation);
    }
    ++st.samples;
  }
  if (!taken || mip) return false;
  return compositeSample(st.acc, n == 1 ? s[0] : fuseSamples(fusion, s, taken), settings.maxOpacity);
}

// Brute force (walk<false>): samples k0 .. k1 - 1 of the run onto st; true when the ray
// terminates (st.stop its sample). A full batch per kernel call (SampleBatch::kCapacity), then,
// once the opacity passes 0.8, half batches, so that fewer samples past termination are valued.
inline bool plainRun(const UnitModality* u, int n, FusionMode fusion, const SceneRay& ray, ModalityMask present,
                     int k0, int k1, const RenderSettings& settings, WalkState& st) {
  const ModalityMask taken = takenModalities(u, n, present);
  bool regions = false;
  SampleBatch b[kMaxModalities];
  for (int m = 0; m < n; ++m) {
    b[m].withCells = u[m].region || u[m].shader;
    regions = regions || (((taken >> m) & 1u) && u[m].region);
  }
  const bool emission = settings.compositing == Compositing::Emission;
  for (int k = k0, count = 0; k < k1; k += count) {
    count = std::min(emission && st.acc.a >= 0.8f ? SampleBatch::kCapacity / 2 : SampleBatch::kCapacity, k1 - k);
    std::uint32_t visible = 0;
    for (int m = 0; m < n; ++m) {
      if (!((taken >> m) & 1u)) continue;
      b[m].setRun(k, count);
      fillUnitBatch(u[m], ray.modality[m], settings.interpolation, b[m]);
      visible |= b[m].visible;
    }
    // No sample visible and none cut: each is taken and leaves the accumulator as it is.
    if (!visible && !regions) {
      st.samples += count * std::popcount(unsigned(taken));
      continue;
    }
    for (int i = 0; i < count; ++i) {
      int slot[kMaxModalities];
      ModalityMask in = 0;
      for (int m = 0; m < n; ++m) {
        if (!((taken >> m) & 1u)) continue;
        const UnitModality& um = u[m];
        if (um.region &&
            outsideRegion(um.region, um.sampleRegion, cellIndex(um.cells, b[m].cell(i)), ray.modality[m], k + i))
          continue;
        slot[m] = i;
        in |= ModalityMask(1u << m);
      }
      if (takeRunPoint(u, n, fusion, b, slot, in, settings, st)) {
        st.done = true;
        st.stop = k + i;
        st.k = k + i + 1;
        return true;
      }
    }
  }
  st.k = k1;
  return false;
}

// A sample of a predicting run whose cells are live in some modality: its number, the modalities
// taken (slot: entry in their batch), those active after t, and its next relevant change.
struct RunVisit {
  int k;
  ModalityMask taken, later;
  int next;
  int slot[kMaxModalities];
};

// Samples k .. k + count - 1 (count <= CellBatch::kCapacity) of the modalities `taken`: their
// block cells located and their live bits read by the kernel (cellBlockBatch) into cells[m];
// returns the samples live in some modality (bit i: sample k + i).
inline std::uint32_t liveCellBatches(const UnitModality* u, int n, const SceneRay& ray, ModalityMask taken, int k,
                                     int count, CellBatch* cells) {
  std::uint32_t live = 0;
  for (int m = 0; m < n; ++m) {
    if (!((taken >> m) & 1u)) continue;
    const UnitModality& um = u[m];
    cellBlockBatch(um.voxels, um.grid, um.origin, um.activity->liveBits.data(), ray.modality[m], k, count, cells[m]);
    live |= cells[m].set;
  }
  return live;
}

// Visits samples k.. of a predicting run (before k1), kBatchSamples at a time, until more than
// kBatchSamples of them have a live cell (walk<true>'s tests at span frame t: live, in the region,
// the cell's state); their numbers into the batches. The cells are located and their live bits
// read by the kernel (cellBlockBatch). `next` is the minimum of st.next and the visits' changes so
// far: once it is t + 1, the earliest there is, the states are read only for SL3's active spans.
// Returns the next sample to visit.
inline int visitRun(const UnitModality* u, int n, const SceneRay& ray, ModalityMask taken, int k, int k1, int t,
                    const WalkState& st, int& next, RunVisit* visits, int& count, SampleBatch* b) {
  count = 0;
  for (int m = 0; m < n; ++m) b[m].count = 0;
  CellBatch cells[kMaxModalities];
  while (k < k1 && count <= SampleBatch::kCapacity - kBatchSamples) {
    const int chunk = std::min(kBatchSamples, k1 - k);
    // The samples live in no modality are zero from t on.
    for (std::uint32_t live = liveCellBatches(u, n, ray, taken, k, chunk, cells); live; live &= live - 1) {
      const int i = std::countr_zero(live);
      RunVisit& v = visits[count];
      v.taken = v.later = 0;
      v.next = INT_MAX;
      for (int m = 0; m < n; ++m) {
        if (!((taken >> m) & 1u) || !((cells[m].set >> i) & 1u)) continue;
        const UnitModality& um = u[m];
        const std::size_t cell = std::size_t(cells[m].cell[i]);
        if (um.region && cutByRegion(um.region, um.sampleRegion, cell, ray.modality[m].position(k + i))) continue;
        if (st.activeSpans || next > t + 1) {
          const CellActivity::State cs = um.activity->stateOf(cell);
          v.next = std::min(v.next, um.activity->nextOf(cell, cs));
          next = std::min(next, v.next);
          if (st.activeSpans && CellActivity::activeFrom(cs, t + 1)) v.later |= ModalityMask(1u << m);
        }
        v.slot[m] = b[m].count;
        b[m].k[b[m].count++] = k + i;
        v.taken |= ModalityMask(1u << m);
      }
      if (v.taken) v.k = k + i, ++count;
    }
    k += chunk;
  }
  return k;
}

// The TRL methods (walk<true> at span frame t): samples k0 .. k1 - 1 of the run onto st, their
// next changes into st.next (and SL3's active spans), up to termination; true when the ray
// terminates (st.stop its sample).
inline bool predictRun(const UnitModality* u, int n, FusionMode fusion, const SceneRay& ray, ModalityMask present,
                       int k0, int k1, const RenderSettings& settings, int t, WalkState& st) {
  const ModalityMask taken = takenModalities(u, n, present);
  SampleBatch b[kMaxModalities];
  for (int m = 0; m < n; ++m) b[m].withCells = u[m].shader != nullptr;
  RunVisit visits[SampleBatch::kCapacity];
  int next = st.next;
  for (int k = k0; k < k1;) {
    int count = 0;
    k = visitRun(u, n, ray, taken, k, k1, t, st, next, visits, count, b);
    for (int m = 0; m < n; ++m)
      if (b[m].count) fillUnitBatch(u[m], ray.modality[m], settings.interpolation, b[m]);
    for (int i = 0; i < count; ++i) {
      const RunVisit& v = visits[i];
      st.next = std::min(st.next, v.next);
      for (int m = 0; m < n; ++m)
        if ((v.later >> m) & 1u) {
          if (st.firstActive[m] == INT_MAX) st.firstActive[m] = v.k;
          st.lastActive[m] = v.k;
        }
      if (takeRunPoint(u, n, fusion, b, v.slot, v.taken, settings, st)) {
        st.done = true;
        st.stop = v.k;
        st.k = v.k + 1;
        return true;
      }
    }
  }
  st.k = k1;
  return false;
}

}  // namespace tvcast
