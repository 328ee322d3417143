#pragma once
#include <climits>
#include <cstdint>

#include "core/dims.h"
#include "core/rgba.h"
#include "core/voxel_type.h"
#include "render/fusion.h"
#include "render/sample_region.h"
#include "render/sample_shader.h"
#include "classify/classifier.h"
#include "trl/cell_activity.h"
#include "trl/cell_grid.h"

namespace tvcast {

// A unit: per modality one block of the span, or none because the unit's samples lie before
// (kBeforeBlock) or after (kAfterBlock) that modality's samples; and its footprint.
inline constexpr int kBeforeBlock = -1, kAfterBlock = -2;
struct BlockUnit {
  int leaf[kMaxModalities];  // per modality: a block of the span, or kBeforeBlock / kAfterBlock
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // footprint, pixels [x0, x1) x [y0, y1)
};

// One modality of a unit as the walk samples it.
struct UnitModality {
  int status = kBeforeBlock;  // a block, or kBefore / kAfter
  const void* data = nullptr;
  VoxelType type = VoxelType::UInt8;
  Dims voxels, cells;   // the block's (its halo included)
  glm::ivec3 lo{0}, hi{0};  // the block's cells, full grid
  glm::ivec3 origin{0};     // the block's first voxel, full grid: a cell position in the block is the grid's less this
  Dims grid;            // the full grid's voxels
  const CellActivity* activity = nullptr;
  const CellGrid* region = nullptr;               // the block's cells of the region; nullptr: none
  const SampleRegion* sampleRegion = nullptr;     // the region in the full grid's index space
  const Classifier* classifier = nullptr;
  // nullptr: unshaded. A static modality's lights from the full grid's normals; a time-varying
  // one's (litFromBlock) from the block's voxels, whose halo holds every voxel its gradients read.
  const SampleShader* shader = nullptr;
  bool litFromBlock = false;
  bool empty = false;   // no voxel of the block is non-empty in the span: its samples are zero
  bool dead = false;    // no cell of the block is active from the walk's frame on (with activity)
  // At a span's first frame: bit per cell changing relevantly from the previous span's last frame
  // (nullptr: none), and whether any cell of the block does.
  const std::uint64_t* changed = nullptr;
  bool changedAny = false;
  double boxLo[3], boxHi[3];  // index-space region of the block's cells (open at the grid's faces)
};

// Whether no cell is active at some frame >= the activity's cursor (a TRL block's; a frame block
// keeps this with its slice).
inline bool noCellLive(const CellActivity& a) {
  for (const std::uint64_t w : a.liveBits)
    if (w) return false;
  return true;
}

struct WalkState {
  Rgba acc;
  int k = 0;            // next sample to take
  bool done = false;    // opaque, or past its last sample
  int next = 0;         // span frame of the first relevant change of the samples composited
  int samples = 0;
  int stop = INT_MAX;   // the sample of early termination
  int firstActive[kMaxModalities], lastActive[kMaxModalities];
  bool activeSpans = true;  // walk: keeps firstActive and lastActive (SL3 refines with them; else unset)
  bool changed = false;  // probe: a sample's cell changed at the span's first frame
};

}  // namespace tvcast
