#pragma once
#include <type_traits>

#include "classify/classifier.h"
#include "core/volume.h"
#include "render/fusion.h"
#include "render/index_ray.h"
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
  const CellGrid* region = nullptr;         // brute force: the cells inside the region; nullptr: all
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

}  // namespace tvcast
