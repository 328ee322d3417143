#include "render/caster.h"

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

template <class T0>
RayResult castSceneT(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges,
                     const RenderSettings& settings) {
  RayResult out;
  Rgba acc;
  const int n = kSingle<T0> ? 1 : scene.count;
  RayIntervals intervals(ranges, n, settings.step_mm);
  while (const auto iv = intervals.next()) {
    for (int k = iv->samples.k0; k <= iv->samples.k1; ++k) {
      CellPosition cp[kSlots<T0>];
      ModalityMask taken = 0;
      for (int m = 0; m < n; ++m) {
        if (!((iv->modalities >> m) & 1u)) continue;
        const ModalitySampler& ms = scene.modality[m];
        const glm::vec3 p = ray.modality[m].position(k);
        cp[m] = locate(ms.volume.dims, p);
        if (ms.region && outsideRegion(ms.region, ms.sampleRegion, cellIndex(ms.region->cells, cp[m]), p)) continue;
        taken |= ModalityMask(1u << m);
      }
      if (takePoint<T0>(scene, cp, taken, settings, acc, out.samples)) {
        out.color = acc;
        return out;
      }
    }
  }
  out.color = finishRay(scene, acc, settings.compositing);
  return out;
}

}  // namespace

RayResult castScene(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges,
                    const RenderSettings& settings) {
  return dispatchScene(scene, [&]<class T0>() { return castSceneT<T0>(scene, ray, ranges, settings); });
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
  RayIntervals intervals(ranges, n, settings.step_mm, from.k);
  while (!terminated) {
    const auto iv = intervals.next();
    if (!iv) break;
    const ModalityMask mask = iv->modalities;
    for (int k = iv->samples.k0; k <= iv->samples.k1; ++k) {
      CellPosition cp[kSlots<T0>];
      ModalityMask active = 0;
      int leapTo = INT_MAX, sampleNext = frames;
      for (int m = 0; m < n; ++m) {
        if (!((mask >> m) & 1u)) continue;
        const ModalitySampler& ms = scene.modality[m];
        const std::ptrdiff_t cell = visitModality(ms, ray.modality[m], k, frame, cp[m], leapTo);
        if (cell < 0) continue;
        const CellActivity::State cs = ms.activity->state[std::size_t(cell)];  // cursor at `frame`
        active |= ModalityMask(1u << m);
        sampleNext = std::min(sampleNext, int(cs.next));
        if (CellActivity::activeFrom(cs, frame + 1)) {
          if (firstActive[m] == INT_MAX) firstActive[m] = k;
          lastActive[m] = k;
        }
      }
      if (!active) {
        k = leapTo - 1;
        continue;
      }
      if (sampleNext < best) {
        minBeforeBest = best;
        best = sampleNext;
        bestK = k;
        accBeforeBest = acc;
      }
      if (takePoint<T0>(scene, cp, active, settings, acc, out.samples)) {
        terminated = true;
        stop = k;
        break;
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
