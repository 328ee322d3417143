#pragma once
#include <glm/glm.hpp>

#include "box.h"
#include "classifier.h"
#include "ray.h"
#include "render_settings.h"
#include "sampler.h"
#include "volume.h"

namespace tvcast {

// A ray in one modality's continuous index space with one sample per step: sample k >= 0 lies at
// world t = k * step_mm and at index position o + k * d. Every method samples this one lattice, so
// leaping over samples never shifts the others.
struct IndexRay {
  glm::dvec3 o{0.0}, d{0.0};  // index space; d is the index-space step per sample
  glm::vec3 of{0.0f}, df{0.0f};
  glm::vec3 position(int k) const { return of + float(k) * df; }
};
IndexRay toIndexRay(const Ray& ray, const glm::dmat4& indexFromWorld, double step_mm);

// Inclusive range of sample numbers k0..k1 (empty when k0 > k1).
struct SampleRange {
  int k0 = 0, k1 = -1;
  bool empty() const { return k0 > k1; }
  SampleRange intersect(const SampleRange& o) const { return {std::max(k0, o.k0), std::min(k1, o.k1)}; }
};
// The samples k >= 0 whose index position lies inside `box` (index space).
SampleRange samplesInBox(const IndexRay& ray, const Box& box);

// The grid box of a volume in index space: [-0.5, n-0.5] on each axis.
Box gridBox(const Dims& d);

struct VolumeView {
  const void* data = nullptr;
  VoxelType type = VoxelType::UInt8;
  Dims dims;
  static VolumeView of(const Volume& v);
};

struct RayResult {
  Rgba color;        // premultiplied
  int samples = 0;   // samples taken
};

struct CellActivity;
struct BrickGrid;

// Front-to-back compositing over samples k0..k1 with early termination at maxOpacity.
RayResult castRay(const VolumeView& volume, const IndexRay& ray, SampleRange range, const Classifier& classifier,
                  const RenderSettings& settings);

// Where the next cast of a ray may start: at sample k with the colour accumulated before it. The
// samples before k are known not to change before frame prefixNext (the first relevant change of
// any of them), so at any frame up to then they composite to exactly `acc`.
struct RayResume {
  int k = 0;
  Rgba acc;
  int prefixNext = 0;
  static RayResume fromStart(const SampleRange& r, int frames) { return {r.k0, {}, frames}; }
};

struct RayPrediction {
  Rgba color;           // premultiplied, the same as castRay's
  int samples = 0;
  int next = 0;         // the ray's next relevant change after `frame`: min over the samples composited
  SampleRange refined;  // SL3: the samples still active at some frame > `frame`
  RayResume resume;     // for the cast at `next`: the first sample that changes then
  bool restart = true;  // ... unless the cast at `next` must start from its interval's start
};

// castRay, and the prediction of when its result can change (../shared/notes/exactness.md, 3):
// over the samples composited up to early termination, the first relevant change of their cells.
// The activity's cursor must be at `frame`. Samples in cells inactive from `frame` on are exactly
// zero and never change again: they are skipped, and with `bricks` whole inactive bricks are leapt.
// `from` resumes the cast (RayResume::fromStart for a cast from the interval's start); the result
// is the same colour as a cast from the start, bit for bit.
RayPrediction castRayPredict(const VolumeView& volume, const IndexRay& ray, SampleRange range,
                             const Classifier& classifier, const RenderSettings& settings,
                             const CellActivity& activity, int frame, const RayResume& from,
                             const BrickGrid* bricks = nullptr);

}  // namespace tvcast
