#pragma once
#include <cstdint>
#include <type_traits>

#include "classify/classifier.h"
#include "core/volume.h"
#include "render/fusion.h"
#include "render/compositing.h"
#include "render/index_ray.h"
#include "render/render_settings.h"
#include "render/sample_kernel.h"
#include "render/sample_region.h"
#include "render/sample_shader.h"
#include "render/sampler.h"

namespace tvcast {

// What the casters sample at one frame: every modality's values, classifier and acceleration
// structures, and a ray in every modality's index space.
struct VolumeView {
  const void* data = nullptr;
  VoxelType type = VoxelType::UInt8;
  Dims dims;
  static VolumeView of(const Volume& v);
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
  const CellGrid* region = nullptr;         // the region's cells (kCellOutside ...); nullptr: no region
  const SampleRegion* sampleRegion = nullptr;  // the region, tested in its kCellPartial cells
  const SampleShader* shader = nullptr;     // shading or gradient opacity; nullptr: none
  const std::uint32_t* quads = nullptr;     // the volume's VoxelQuads words (8-bit, trilinear); nullptr: none
  const std::uint8_t* brickMax = nullptr;   // with quads, their brick maxima (plain casts' zero test)
};

// The modalities of a study at one frame and how their samples fuse.
struct SceneSampler {
  ModalitySampler modality[kMaxModalities];
  int count = 0;
  FusionMode fusion = FusionMode::Overlay;
};

// A ray in every modality's index space; sample k is the same world point (t = (k + offset) * step) in all.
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
inline Rgba fusedSample(const SceneSampler& scene, const Rgba* s, ModalityMask mask) {
  if constexpr (kSingle<T0>) return s[0];
  else return fuseSamples(scene.fusion, s, mask);
}

// Regions (docs/exactness.md §10). Brute force: whether sample k of `ray`, in `cell` of the
// region's cells, lies outside the region (cells nullptr: no region); its position is computed
// only in a cut cell.
inline bool outsideRegion(const CellGrid* cells, const SampleRegion* region, std::size_t cell, const IndexRay& ray, int k) {
  if (!cells) return false;
  const std::uint8_t f = cells->flag[cell];
  return f == kCellOutside || (f == kCellPartial && !region->contains(ray.position(k)));
}
// The TRL methods, for a sample in a live cell (a cell outside the region is never live): whether
// the region leaves the sample out.
inline bool cutByRegion(const CellGrid* cells, const SampleRegion* region, std::size_t cell, const glm::vec3& p) {
  return cells && cells->flag[cell] == kCellPartial && !region->contains(p);
}

// The classified sample of `value` at located cell c of a grid of voxels `data` (of `type`, dims
// d): the classifier's colour, lit by `shader` (nullptr: unshaded). Every caster lights through it.
inline Rgba litSample(const Classifier& classifier, const SampleShader* shader, float value, const void* data,
                      VoxelType type, const Dims& d, const CellPosition& c, Interpolation interp) {
  const Rgba s = classifier.classify(value);
  if (!shader || !(s.a > 0.0f)) return s;
  return shader->apply(s, data, type, d, c, interp);
}

// MIP: takes modality m's value into the accumulator when it classifies to non-zero.
inline void mipTakeClassified(Rgba& acc, int m, float value, const Classifier& classifier) {
  if (classifier.classify(value).a > 0.0f) mipTake(acc, m, value);
}

// The casters value and classify a ray's samples a batch at a time (fillBatch: kBatchSamples
// when they predict, SampleBatch::kCapacity in plain casts), then
// composite them one by one in ray order; past early termination a batch's samples are neither
// composited nor counted, so colours and counts are those of a cast sample by sample.
inline constexpr int kBatchSamples = 16;

// Samples b.k[0 .. b.count) of modality ms along `ray`, valued and classified: by the SIMD kernel
// where it can sample the grid, else by the scalar functions (the same bits).
inline void fillBatch(const ModalitySampler& ms, const IndexRay& ray, Interpolation interp, SampleBatch& b) {
  const VolumeView& v = ms.volume;
  if (batchSamplable(v.dims)) {
    sampleBatch(v.data, ms.quads, v.type, v.dims, interp, ms.classifier->table(), ray, b);
    return;
  }
  b.visible = 0;
  for (int i = 0; i < b.count; ++i) {
    const CellPosition cell = locate(v.dims, ray.position(b.sample(i)));
    if (b.withCells) b.ci[i] = cell.i, b.cj[i] = cell.j, b.ck[i] = cell.k, b.wx[i] = cell.wx, b.wy[i] = cell.wy, b.wz[i] = cell.wz;
    b.value[i] = sampleView(v, cell, interp);
    const Rgba c = ms.classifier->classify(b.value[i]);
    b.r[i] = c.r, b.g[i] = c.g, b.b[i] = c.b, b.a[i] = c.a;
    if (c.a > 0.0f) b.visible |= std::uint32_t(1) << i;
  }
}

// fillBatch of two rays of the same modality, b0 along ray0 and b1 along ray1: one kernel call for
// both where the kernel can sample the grid (sampleBatchPair), each batch's bits as fillBatch's.
inline void fillBatchPair(const ModalitySampler& ms, const IndexRay& ray0, const IndexRay& ray1, Interpolation interp,
                          SampleBatch& b0, SampleBatch& b1) {
  const VolumeView& v = ms.volume;
  if (!batchSamplable(v.dims)) {
    fillBatch(ms, ray0, interp, b0);
    fillBatch(ms, ray1, interp, b1);
    return;
  }
  sampleBatchPair(v.data, ms.quads, ms.brickMax, v.type, v.dims, interp, ms.classifier->table(), ray0, b0, ray1, b1);
}

// One lattice point of a ray in every caster: the samples of the modalities in `active` onto the
// accumulator (compositing.h); true when the ray terminates there. Adds the samples taken to
// `samples`. Modality m's value and colour are entry slot[m] of batch b[m]; cp[m] is its cell,
// read by the shader only.
template <class T0>
inline bool takeBatchPoint(const SceneSampler& scene, const SampleBatch* b, const int* slot, const CellPosition* cp,
                           ModalityMask active, const RenderSettings& settings, Rgba& acc, int& samples) {
  const int n = kSingle<T0> ? 1 : scene.count;
  if (settings.compositing == Compositing::Mip) {
    for (int m = 0; m < n; ++m) {
      if (!((active >> m) & 1u)) continue;
      if (b[m].a[slot[m]] > 0.0f) mipTake(acc, m, b[m].value[slot[m]]);
      ++samples;
    }
    return false;
  }
  Rgba s[kSlots<T0>];
  for (int m = 0; m < n; ++m) {
    if (!((active >> m) & 1u)) continue;
    const ModalitySampler& ms = scene.modality[m];
    s[m] = b[m].color(slot[m]);
    if (ms.shader && s[m].a > 0.0f)
      s[m] = ms.shader->apply(s[m], ms.volume.data, ms.volume.type, ms.volume.dims, cp[m], settings.interpolation);
    ++samples;
  }
  return compositeSample(acc, fusedSample<T0>(scene, s, active), settings.maxOpacity);
}

// A ray's pixel from its accumulator: the colour composited, or under MIP each modality's maximum
// classified (classifier(m): modality m's) and the modalities fused.
template <class ClassifierOf>
inline Rgba finishRayWith(int n, FusionMode fusion, const Rgba& acc, Compositing c, const ClassifierOf& classifier) {
  if (c == Compositing::Emission) return acc;
  Rgba s[kMaxModalities];
  ModalityMask mask = 0;
  for (int m = 0; m < n; ++m) {
    float v;
    if (!mipMaximum(acc, m, v)) continue;
    s[m] = classifier(m).classify(v);
    mask |= ModalityMask(1u << m);
  }
  if (!mask) return {};
  return n == 1 ? s[0] : fuseSamples(fusion, s, mask);
}

inline Rgba finishRay(const SceneSampler& scene, const Rgba& acc, Compositing c) {
  return finishRayWith(scene.count, scene.fusion, acc, c,
                       [&](int m) -> const Classifier& { return *scene.modality[m].classifier; });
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

}  // namespace tvcast
