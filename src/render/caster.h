#pragma once
#include <glm/glm.hpp>

#include <climits>

#include "render/index_ray.h"
#include "render/render_settings.h"
#include "render/scene_sampler.h"

namespace tvcast {

struct RayResult {
  Rgba color;        // premultiplied
  int samples = 0;   // samples taken (one per modality sampled at a lattice point)
};

// Brute force: front-to-back compositing over the ray's interval list (ranges[m]: the samples of
// modality m), with early termination at maxOpacity. Every sample of an interval samples each of
// its modalities; a modality's sample is zero outside its region.
RayResult castScene(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges,
                    const RenderSettings& settings);

// Whether castScene's rays of `scene` are plain: one modality, unclipped, unshaded, emission.
bool plainCasts(const SceneSampler& scene, const RenderSettings& settings);

// castScene of two rays of a plain scene (plainCasts), out[j] ray j's over ranges[j]. Each ray's
// compositing is a chain of dependent steps (about ten cycles per visible sample); taken in
// turns, the two chains overlap. Each result is castScene's, bit for bit and in its count.
void castPlainPair(const SceneSampler& scene, const IndexRay* const rays[2], const SampleRange ranges[2],
                   const RenderSettings& settings, RayResult out[2]);

// One modality over samples k0..k1 (castScene with one modality).
RayResult castRay(const VolumeView& volume, const IndexRay& ray, SampleRange range, const Classifier& classifier,
                  const RenderSettings& settings);

// Where the next cast of a ray may start: at sample k with the colour accumulated before it. The
// samples before k are known not to change before frame prefixNext (the first relevant change of
// any of them), so at any frame up to then they composite to exactly `acc`.
struct RayResume {
  int k = 0;
  Rgba acc;
  int prefixNext = 0;
  static RayResume fromStart(int frames) { return {INT_MIN, {}, frames}; }
};

struct RayPrediction {
  Rgba color;           // premultiplied, the same as castScene's
  int samples = 0;
  int next = 0;         // the ray's next relevant change after `frame`: min over the samples composited
  RayResume resume;     // for the cast at `next`: the first sample that changes then
  bool restart = true;  // ... unless the cast at `next` must start from its interval's start
};

// castScene, and the prediction of when its result can change (docs/exactness.md §3-4):
// over the samples composited up to early termination, the first relevant change of the cells of
// the modalities sampled there. Every modality's activity cursor must be at `frame`. A modality's
// sample in a cell inactive from `frame` on is exactly zero and never changes again: it is not
// taken, and where no modality of an interval is active (whole bricks with `bricks`) samples are
// leapt. `from` resumes the cast (RayResume::fromStart: from the start); the colour is the same as
// a cast from the start, bit for bit. With `refined` (SL3), refined[m] receives modality m's
// samples still active at some frame > `frame`.
RayPrediction castScenePredict(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges,
                               const RenderSettings& settings, int frame, const RayResume& from,
                               SampleRange* refined = nullptr);

}  // namespace tvcast
