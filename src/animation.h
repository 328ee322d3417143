#pragma once
#include <filesystem>
#include <optional>
#include <vector>

#include "frame_stats.h"
#include "sequence.h"
#include "loaded_study.h"
#include "study.h"

namespace tvcast {

struct AnimationOptions {
  std::filesystem::path outDir;
  int firstFrame = 0, lastFrame = -1;   // inclusive; lastFrame -1: the last frame
  bool floatFrames = false;
  std::optional<std::filesystem::path> statsFile;
  bool progress = false;                // a progress bar on stderr
};

struct AnimationResult {
  double trlSeconds = 0.0;         // building the TRL (part of the pre-processing)
  double preprocessSeconds = 0.0;  // the TRL and the method's own pre-processing
  std::vector<FrameStats> frames;
};

// World-space (mm) box of the modalities' grids.
void worldBounds(const std::vector<Sequence>& seqs, glm::dvec3& lo, glm::dvec3& hi);

// Renders the study's animation with its render settings: DIR/frame_NNNN.png per frame, optional
// DIR/frame_NNNN.exr, DIR/animation.gif; all outputs appear together or not at all.
AnimationResult renderAnimation(const LoadedStudy& study, const AnimationOptions& options);

}  // namespace tvcast
