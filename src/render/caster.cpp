#include "render/caster.h"

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <type_traits>

#include "render/brick_grid.h"
#include "render/compositing.h"
#include "render/modality_visit.h"
#include "render/ray_intervals.h"
#include "trl/cell_activity.h"
#include "trl/cell_grid.h"

namespace tvcast {

namespace {

constexpr int kBatch = kBatchSamples;
// Plain casts (brute force, and the coherent methods' casts without prediction) have no
// per-sample bookkeeping: a full batch per kernel call amortizes the call better, while the
// predicting casts, whose rays often stop or resume within a few samples, keep the smaller batch
// (either is faster where it is used: tvcast bench studies/fireball.json). Once a ray's opacity
// passes kNearlyOpaque, a plain cast goes on in the smaller batch too, so that fewer samples past
// its early termination are taken for nothing (the batch size changes no colour or count).
constexpr int kPlainBatch = SampleBatch::kCapacity;
constexpr float kNearlyOpaque = 0.8f;

// A plain cast (plainCasts): one modality, so one interval, its samples from k >= 0 (as
// RayIntervals lists them); only a batch's visible samples are composited (bit i of
// SampleBatch::visible: a[i] > 0, the test compositeSample starts with), in ray order, the others
// would leave the accumulator as it is. A batch at a time, so that castPlainPair can take two rays
// in turns (a plain castScene is a pair whose second ray is empty).
struct PlainRay {
  const IndexRay* ray;
  int k, k1;  // the next sample and the last one, lattice numbers
  Rgba acc;
  int samples = 0;
  bool live;
  SampleBatch b;

  PlainRay(const IndexRay& r, SampleRange range) : ray(&r), k(std::max(range.k0, 0)), k1(range.k1), live(k <= k1) {}
  // The next batch, valued and classified; the batch size as in castSceneT.
  void setBatch() { b.setRun(k, std::min(acc.a >= kNearlyOpaque ? kBatch : kPlainBatch, k1 - k + 1)); }
  void sample(const ModalitySampler& ms, Interpolation interp) {
    setBatch();
    fillBatch(ms, *ray, interp, b);
  }
  // Composites visible sample i (the next of the batch's in ray order); true when the ray ends.
  bool take(int i, float maxOpacity) {
    if (!compositeSample(acc, b.color(i), maxOpacity)) return false;
    samples += i + 1;
    live = false;
    return true;
  }
  // After the batch's visible samples, when the ray has not ended: its samples counted.
  void pass() {
    samples += b.count;
    k += b.count;
    live = k <= k1;
  }
};

template <class T0>
RayResult castSceneT(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges,
                     const RenderSettings& settings) {
  RayResult out;
  Rgba acc;
  const int n = kSingle<T0> ? 1 : scene.count;
  RayIntervals intervals(ranges, n, settings.step_mm);
  SampleBatch b[kSlots<T0>];
  for (int m = 0; m < n; ++m) b[m].withCells = scene.modality[m].region || scene.modality[m].shader;  // their cells
  const bool emission = settings.compositing == Compositing::Emission;
  while (const auto iv = intervals.next()) {
    for (int k0 = iv->samples.k0, count = 0; k0 <= iv->samples.k1; k0 += count) {
      count = std::min(emission && acc.a >= kNearlyOpaque ? kBatch : kPlainBatch, iv->samples.k1 - k0 + 1);
      for (int m = 0; m < n; ++m) {
        if (!((iv->modalities >> m) & 1u)) continue;
        b[m].setRun(k0, count);
        fillBatch(scene.modality[m], ray.modality[m], settings.interpolation, b[m]);
      }
      // One modality, unclipped, all samples zero: each is taken and leaves the accumulator as it is.
      if (kSingle<T0> && !scene.modality[0].region && !b[0].anyVisible()) {
        out.samples += count;
        continue;
      }
      for (int i = 0; i < count; ++i) {
        CellPosition cp[kSlots<T0>];
        int slot[kSlots<T0>];
        ModalityMask taken = 0;
        for (int m = 0; m < n; ++m) {
          if (!((iv->modalities >> m) & 1u)) continue;
          const ModalitySampler& ms = scene.modality[m];
          slot[m] = i;
          if (b[m].withCells) {
            cp[m] = b[m].cell(i);
            if (ms.region && outsideRegion(ms.region, ms.sampleRegion, cellIndex(ms.region->cells, cp[m]), ray.modality[m], k0 + i))
              continue;
          }
          taken |= ModalityMask(1u << m);
        }
        if (takeBatchPoint<T0>(scene, b, slot, cp, taken, settings, acc, out.samples)) {
          out.color = acc;
          return out;
        }
      }
    }
  }
  out.color = finishRay(scene, acc, settings.compositing);
  return out;
}

}  // namespace

RayResult castScene(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges,
                    const RenderSettings& settings) {
  if (plainCasts(scene, settings)) {  // a pair whose second ray has no samples
    const IndexRay* rays[2] = {&ray.modality[0], &ray.modality[0]};
    const SampleRange pair[2] = {ranges[0], SampleRange{}};
    RayResult out[2];
    castPlainPair(scene, rays, pair, settings, out);
    return out[0];
  }
  return dispatchScene(scene, [&]<class T0>() { return castSceneT<T0>(scene, ray, ranges, settings); });
}

bool plainCasts(const SceneSampler& scene, const RenderSettings& settings) {
  return scene.count == 1 && !scene.modality[0].region && !scene.modality[0].shader &&
         settings.compositing == Compositing::Emission;
}

void castPlainPair(const SceneSampler& scene, const IndexRay* const rays[2], const SampleRange ranges[2],
                   const RenderSettings& settings, RayResult out[2]) {
  PlainRay r[2] = {{*rays[0], ranges[0]}, {*rays[1], ranges[1]}};
  const ModalitySampler& ms = scene.modality[0];
  while (r[0].live || r[1].live) {
    if (r[0].live && r[1].live) {  // both batches in one call
      r[0].setBatch();
      r[1].setBatch();
      fillBatchPair(ms, *r[0].ray, *r[1].ray, settings.interpolation, r[0].b, r[1].b);
    } else {
      for (PlainRay& ray : r)
        if (ray.live) ray.sample(ms, settings.interpolation);
    }
    // Ray 0's and ray 1's visible samples in turns, each ray's in its order.
    std::uint32_t v0 = r[0].live ? r[0].b.visible : 0, v1 = r[1].live ? r[1].b.visible : 0;
    while (v0 | v1) {
      if (v0) {
        const int i = std::countr_zero(v0);
        v0 = r[0].take(i, settings.maxOpacity) ? 0 : v0 & (v0 - 1);
      }
      if (v1) {
        const int i = std::countr_zero(v1);
        v1 = r[1].take(i, settings.maxOpacity) ? 0 : v1 & (v1 - 1);
      }
    }
    for (PlainRay& ray : r)
      if (ray.live) ray.pass();
  }
  for (int j = 0; j < 2; ++j) out[j] = {r[j].acc, r[j].samples};
}

RayResult castRay(const VolumeView& v, const IndexRay& ray, SampleRange range, const Classifier& classifier,
                  const RenderSettings& settings) {
  SceneSampler scene;
  scene.count = 1;
  scene.modality[0].volume = v;
  scene.modality[0].classifier = &classifier;
  SceneRay r;
  r.modality[0] = ray;
  return castScene(scene, r, &range, settings);
}

namespace {

// The TRL methods visit samples one by one (cells, activity, leaps) up to kBatch of them with some
// modality active, take their values and colours together (fillBatch), then composite and
// predict in ray order. Trivial, so that a ray's array of them costs nothing to set up: a visit
// writes every member that is read (slot for its active modalities, cp for the shaded ones).
struct Visit {
  int k;
  ModalityMask active, later;  // modalities sampled; those whose cell is active after `frame`
  int next;                    // the sample's first relevant change
  int slot[kMaxModalities];    // its entry in each active modality's batch
  CellPosition cp[kMaxModalities];
};

// Visits samples k.. of interval iv into `visits` and the batches until kBatch of them have some
// modality active or the interval ends; returns the next sample to visit. Without `States` the
// cells' states are not read: each visit's `next` is `frames` and `later` empty (for a caller that
// needs neither: no SL3 ranges, and a next change at frame + 1 already, the earliest there is).
// Inlined into predictT, as the single instantiation was (left to the compiler, the two made
// Coh-SL3 about 1 % slower: tvcast bench studies/fireball.json).
template <class T0, bool States>
[[gnu::always_inline]] inline int visitSamples(const SceneSampler& scene, const SceneRay& ray, const RayInterval& iv,
                                               int k, int frame, int frames, Visit* visits, int& count,
                                               SampleBatch* b) {
  const int n = kSingle<T0> ? 1 : scene.count;
  count = 0;
  for (int m = 0; m < n; ++m) b[m].count = 0;
  IntervalCells<kSlots<T0>> cells(scene, ray, iv, n);
  while (k <= iv.samples.k1 && count < kBatch) {
    const int i = cells.at(k);
    if (!cells.anyLive(i)) {
      k = cells.pastZeros(k, i, frame);
      continue;
    }
    Visit& v = visits[count];
    v.active = v.later = 0;
    v.next = frames;
    for (int m = 0; m < n; ++m) {
      if (!((iv.modalities >> m) & 1u) || !cells.live(m, i)) continue;
      const ModalitySampler& ms = scene.modality[m];
      const std::ptrdiff_t cell = liveCell(ms, ray.modality[m], cells.cells(m), i, k);
      if (cell < 0) continue;
      if (ms.shader) v.cp[m] = cells.cells(m).position(i);  // read by the shader only
      v.active |= ModalityMask(1u << m);
      if constexpr (States) {
        const CellActivity::State cs = ms.activity->stateOf(std::size_t(cell));  // cursor at `frame`
        v.next = std::min(v.next, ms.activity->nextOf(std::size_t(cell), cs));
        if (CellActivity::activeFrom(cs, frame + 1)) v.later |= ModalityMask(1u << m);
      }
      v.slot[m] = b[m].count;
      b[m].k[b[m].count++] = k;
    }
    if (!v.active) {  // cut by the regions
      ++k;
      continue;
    }
    v.k = k++;
    ++count;
  }
  return k;
}

template <class T0>
RayPrediction predictT(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges,
                       const RenderSettings& settings, int frame, const RayResume& from, SampleRange* refined) {
  RayPrediction out;
  const int n = kSingle<T0> ? 1 : scene.count;
  const int frames = scene.modality[0].activity->frames;
  Rgba acc = from.acc;
  int firstActive[kMaxModalities], lastActive[kMaxModalities];
  for (int m = 0; m < n; ++m) firstActive[m] = INT_MAX, lastActive[m] = -1;
  bool terminated = false;
  int stop = INT_MAX;
  // The first sample whose next relevant change is the earliest so far, and the minimum before it.
  int best = frames, bestK = INT_MAX, minBeforeBest = frames;
  Rgba accBeforeBest;
  Visit visits[kBatch];
  SampleBatch b[kSlots<T0>];
  RayIntervals intervals(ranges, n, settings.step_mm, from.k);
  while (!terminated) {
    const auto iv = intervals.next();
    if (!iv) break;
    for (int k = iv->samples.k0; k <= iv->samples.k1 && !terminated;) {
      int count = 0;
      // Once the earliest change is at frame + 1, no later sample changes `best`; only SL3's ranges
      // still need the states.
      k = refined || best > frame + 1 ? visitSamples<T0, true>(scene, ray, *iv, k, frame, frames, visits, count, b)
                                      : visitSamples<T0, false>(scene, ray, *iv, k, frame, frames, visits, count, b);
      for (int m = 0; m < n; ++m)
        if (b[m].count) fillBatch(scene.modality[m], ray.modality[m], settings.interpolation, b[m]);
      for (int i = 0; i < count; ++i) {
        const Visit& v = visits[i];
        for (int m = 0; m < n; ++m)
          if ((v.later >> m) & 1u) {
            if (firstActive[m] == INT_MAX) firstActive[m] = v.k;
            lastActive[m] = v.k;
          }
        if (v.next < best) {
          minBeforeBest = best;
          best = v.next;
          bestK = v.k;
          accBeforeBest = acc;
        }
        if (takeBatchPoint<T0>(scene, b, v.slot, v.cp, v.active, settings, acc, out.samples)) {
          terminated = true;
          stop = v.k;
          break;
        }
      }
    }
  }
  out.color = finishRay(scene, acc, settings.compositing);
  out.next = std::min(from.prefixNext, best);
  // Resume where the next change is when it is among the samples visited; when it is among the
  // samples before from.k (or there is none), the next cast starts over.
  out.restart = !(best < from.prefixNext);
  if (!out.restart) out.resume = {bestK, accBeforeBest, std::min(from.prefixNext, minBeforeBest)};
  if (refined)
    for (int m = 0; m < n; ++m) refined[m] = refineSl3(ranges[m], firstActive[m], lastActive[m], stop, from.k);
  return out;
}

}  // namespace

RayPrediction castScenePredict(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges,
                               const RenderSettings& settings, int frame, const RayResume& from, SampleRange* refined) {
  return dispatchScene(scene, [&]<class T0>() { return predictT<T0>(scene, ray, ranges, settings, frame, from, refined); });
}

}  // namespace tvcast
