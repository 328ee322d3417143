#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "classify/transfer_function.h"
#include "core/camera.h"
#include "core/sequence.h"
#include "render/fusion.h"
#include "render/sample_region.h"
#include "render/sample_shader.h"
#include "trl/cell_grid.h"
#include "trl/trl.h"

namespace tvcast {

// The data model every method renders.
// The data every method renders for one modality: its TRL (a static modality's has one frame),
// the decoded frames brute force reads, its transfer function, and the study's region in its index
// space with its cells (kCellOutside / kCellInside / kCellPartial; both nullptr: no region).
struct ModalityData {
  std::shared_ptr<Trl> trl;
  Sequence decoded;
  TransferFunction tf;
  std::shared_ptr<const CellGrid> region;
  std::shared_ptr<const SampleRegion> sampleRegion;
  std::shared_ptr<const GradientVolume> gradients;  // a static modality's, when its tf uses them
};

// The shader of a modality whose transfer function uses the gradient (nullptr: none) in a view. A
// static modality's normals are the study's (computed here when the data has none yet).
std::unique_ptr<SampleShader> makeShader(const ModalityData& data, const Camera& camera);

// `region`: the study's region for this modality in its index space (nullptr: none); the TRL codes
// the voxels of the cells not outside it (voxelsOfCells). spanFrames > 0: the TRL restarts at
// every time span's first frame (Trl::build), so the frames are those of an out-of-core store with
// spans of that length.
ModalityData makeModalityData(const Sequence& raw, const TransferFunction& tf, double tolerance = 0.0,
                              std::shared_ptr<const SampleRegion> region = nullptr, int spanFrames = 0);

// The modalities of a study, each on its own grid, and how their samples fuse.
struct Scene {
  std::vector<ModalityData> modalities;
  FusionMode fusion = FusionMode::Overlay;

  // The study's frames: those of its time-varying modalities (1 when all are static).
  int frames() const;
  // Throws std::invalid_argument unless there are 1..kMaxModalities modalities and every
  // time-varying one has the same number of frames.
  void check() const;
};

}  // namespace tvcast
