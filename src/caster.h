#pragma once
#include <glm/glm.hpp>

#include <climits>
#include <type_traits>

#include "box.h"
#include "classifier.h"
#include "fusion.h"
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
  int samples = 0;   // samples taken (one per modality sampled at a lattice point)
};

struct CellActivity;
struct BrickGrid;
struct CellGrid;

// One modality as a caster samples it at one frame.
struct ModalitySampler {
  VolumeView volume;                        // the values at the frame
  const Classifier* classifier = nullptr;
  const CellActivity* activity = nullptr;   // TRL methods: cursor at the frame
  const BrickGrid* bricks = nullptr;        // TRL methods: bricks to leap (SL3, Simul); nullptr: none
  const CellGrid* region = nullptr;         // brute force: the cells inside the region; nullptr: all
};

// The modalities of a study at one frame and how their samples fuse.
struct SceneSampler {
  ModalitySampler modality[kMaxModalities];
  int count = 0;
  FusionMode fusion = FusionMode::Overlay;
};

// A ray in every modality's index space; sample k is the same world point (t = k * step) in all.
struct SceneRay {
  IndexRay modality[kMaxModalities];
};

// Value of a located sample of a volume of any voxel type.
inline float sampleView(const VolumeView& v, const CellPosition& c, Interpolation interp) {
  switch (v.type) {
    case VoxelType::UInt8: return sampleAt(static_cast<const std::uint8_t*>(v.data), v.dims, c, interp);
    case VoxelType::UInt16: return sampleAt(static_cast<const std::uint16_t*>(v.data), v.dims, c, interp);
    case VoxelType::Float32: return sampleAt(static_cast<const float*>(v.data), v.dims, c, interp);
  }
  return 0.0f;
}

// The casters' loops are compiled twice: for any modalities (T0 = void) and for a study of one
// modality of voxel type T0, where the modality loop, the type dispatch and the fusion vanish.
// A single modality's fused sample is its own sample, so both give the same bits.
template <class T0>
constexpr bool kSingle = !std::is_void_v<T0>;
// The modalities a loop over one sample keeps samples for.
template <class T0>
constexpr int kSlots = kSingle<T0> ? 1 : kMaxModalities;

template <class T0>
inline float sampleOf(const ModalitySampler& ms, const CellPosition& c, Interpolation interp) {
  if constexpr (kSingle<T0>) return sampleAt(static_cast<const T0*>(ms.volume.data), ms.volume.dims, c, interp);
  else return sampleView(ms.volume, c, interp);
}

template <class T0>
inline Rgba fusedSample(const SceneSampler& scene, const Rgba* s, ModalityMask mask) {
  if constexpr (kSingle<T0>) return s[0];
  else return fuseSamples(scene.fusion, s, mask);
}

// Calls f.template operator()<T0>() with T0 the voxel type of a one-modality scene, else void.
template <class F>
decltype(auto) dispatchScene(const SceneSampler& scene, F&& f) {
  if (scene.count == 1) {
    switch (scene.modality[0].volume.type) {
      case VoxelType::UInt8: return f.template operator()<std::uint8_t>();
      case VoxelType::UInt16: return f.template operator()<std::uint16_t>();
      case VoxelType::Float32: return f.template operator()<float>();
    }
  }
  return f.template operator()<void>();
}

// Brute force: front-to-back compositing over the ray's interval list (ranges[m]: the samples of
// modality m), with early termination at maxOpacity. Every sample of an interval samples each of
// its modalities; a modality's sample is zero outside its region.
RayResult castScene(const SceneSampler& scene, const SceneRay& ray, const SampleRange* ranges,
                    const RenderSettings& settings);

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

// castScene, and the prediction of when its result can change (../shared/notes/exactness.md, 3):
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
