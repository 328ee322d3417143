#pragma once
#include <filesystem>
#include <optional>
#include <vector>

#include "core/sequence.h"
#include "render/frame_stats.h"
#include "render/renderer.h"
#include "study/loaded_study.h"
#include "study/study.h"

namespace tvcast {

struct AnimationOptions {
  std::filesystem::path outDir;
  int firstFrame = 0, lastFrame = -1;   // inclusive; lastFrame -1: the last frame
  bool floatFrames = false;
  std::optional<std::filesystem::path> statsFile;
  bool progress = false;                // a progress bar on stderr
  // Out of core (a block store under this many bytes; --memory-budget): also when the study has
  // an out_of_core section. 0: as the study says.
  std::size_t memoryBudget = 0;
};

struct AnimationResult {
  double trlSeconds = 0.0;         // building the TRL (part of the pre-processing)
  double preprocessSeconds = 0.0;  // the TRL and the method's own pre-processing
  bool outOfCore = false;
  double storeSeconds = 0.0;       // opening or building the block store (out of core)
  std::size_t peakResidentBytes = 0;  // resident blocks at most (out of core)
  std::vector<FrameStats> frames;
};

// World-space (mm) box of the modalities' grids.
void worldBounds(const std::vector<Sequence>& seqs, glm::dvec3& lo, glm::dvec3& hi);

// Renders frames first..last (inclusive, 0-based; last -1: the last frame) of the study, in core
// or, with an out_of_core section or memoryBudget > 0, out of core, handing each frame to `sink` in
// order. Writes no frame file (out of core: the block store, when it must be built). Throws when the
// frames are outside the study's.
AnimationResult renderStudyFrames(const LoadedStudy& study, int first, int last, std::size_t memoryBudget,
                                  const FrameSink& sink);

// Frame f as its PNG shows it: RGB8 (toRgb8's layout) over the study's background, annotated (name,
// time, colour bars) when the study's output says so.
std::vector<unsigned char> frameRgb8(const LoadedStudy& study, int f, const Image& image);

// Renders the study's animation with its render settings: DIR/frame_NNNN.png per frame, optional
// DIR/frame_NNNN.exr, DIR/animation.gif; all outputs appear together or not at all.
AnimationResult renderAnimation(const LoadedStudy& study, const AnimationOptions& options);

}  // namespace tvcast
