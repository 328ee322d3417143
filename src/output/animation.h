#pragma once
#include <filesystem>
#include <optional>
#include <vector>

#include "core/sequence.h"
#include "output/animation_writer.h"
#include "render/frame_stats.h"
#include "render/renderer.h"
#include "study/loaded_study.h"
#include "study/study.h"

namespace tvcast {

// World-space (mm) box of the modalities' grids.
void worldBounds(const std::vector<Sequence>& seqs, glm::dvec3& lo, glm::dvec3& hi);

// The part of the frames one process renders (an MPI rank's share); by default all of it.
struct FrameShare {
  // Sort-first: only the pixels [x, x + w) x [y, y + h) of each frame (the sink's images are that size).
  struct Tile {
    int x = 0, y = 0, w = 0, h = 0;
  };
  std::optional<Tile> tile;
  // In core, a TRL of frames first..last only (a time decomposition's run: its own frames read,
  // its first frame cast in full); every frame is still the whole study's frame, bit for bit
  // (the decoded values do not depend on where the TRL starts: docs/exactness.md).
  bool ownTrl = false;
};

// Renders frames first..last (inclusive, 0-based; last -1: the last frame) of the study, in core
// or, with an out_of_core section or memoryBudget > 0, out of core, handing each frame to `sink` in
// order. Writes no frame file (out of core: the block store, when it must be built). Throws when the
// frames are outside the study's.
AnimationResult renderStudyFrames(const LoadedStudy& study, int first, int last, std::size_t memoryBudget,
                                  const FrameSink& sink, const FrameShare& share = {});

// Renders the study's animation with its render settings: DIR/frame_NNNN.png per frame, optional
// DIR/frame_NNNN.exr, DIR/animation.gif; all outputs appear together or not at all.
AnimationResult renderAnimation(const LoadedStudy& study, const AnimationOptions& options);

}  // namespace tvcast
