#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <vector>

#include "render/render_settings.h"
#include "study/loaded_study.h"

namespace tvcast {

struct SweepOptions {
  std::vector<Method> methods;  // every method by default
  bool quick = false;           // fewer knob settings
  // When set: BF-SL1's error against the reference at the first frame, with the jitter on and
  // off at the study's step, as error-jitter-on.png and error-jitter-off.png in this folder.
  std::filesystem::path errorImages;
};

// Speed against accuracy on one study, in one process. The reference is brute force on the raw
// frames (no TRL), with a step of 1/8 of the finest voxel spacing, no early termination and
// trilinear interpolation. Around the study's own settings one knob at a time is varied — the
// step, the early-termination opacity, the interpolation and the lossy TRL's tolerance epsilon
// (changes of at most epsilon times a modality's value range are not coded) — and every method
// is timed at every setting (TRL, pre-processing and all frames) and its frames compared with the
// reference: PSNR, SSIM, the structured error's share and largest difference per frame. JSON: {"reference": {...}, "points": [...]}.
nlohmann::json runAccuracySweep(const LoadedStudy& study, const SweepOptions& options);

}  // namespace tvcast
