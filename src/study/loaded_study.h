#pragma once
#include <memory>
#include <vector>

#include "classify/transfer_function.h"
#include "core/sequence.h"
#include "core/study_frames.h"
#include "render/scene.h"
#include "study/region.h"
#include "study/study.h"

namespace tvcast {

// A study with its modalities read: each modality's frames on its own grid (its registration
// transform already in its worldFromIndex), its transfer function, and the region that clips it.
struct LoadedStudy {
  Study study;
  std::vector<Sequence> sequences;
  std::vector<TransferFunction> tfs;
  std::vector<std::shared_ptr<const Region>> regions;  // per modality; nullptr: not clipped
  // Per modality: from frame `first` on, `tf` (ascending; the study's transfer_function_changes).
  struct TransferFunctionChange {
    int first;
    TransferFunction tf;
  };
  std::vector<std::vector<TransferFunctionChange>> tfChanges;

  // Frames first..last of the study as a study of their own (its frame 0 is this one's `first`):
  // each time-varying modality's frames cut to them, the transfer functions those in effect.
  LoadedStudy window(int first, int last) const;

  // Every modality's transfer function at frame t.
  std::vector<TransferFunction> transferFunctionsAt(int t) const;

  // The study's frames (those of its time-varying modalities).
  int frames() const;
  // Those frames, and the first modality whose frames do not fit the others'.
  StudyFrames studyFrames() const;
  // Builds every modality's TRL with its region applied: what every method renders. Changes of at
  // most toleranceFraction times a modality's value range are not coded (the lossy TRL's epsilon;
  // 0: lossless). Throws InputError naming the study file when the modalities do not fit together.
  // spanFrames > 0: the TRLs restart at every time span (as an out-of-core store with those spans).
  Scene makeScene(double toleranceFraction = 0.0, int spanFrames = 0) const;

  // The transfer function modality i's TRL is coded with: its empty threshold is the lowest of
  // the modality's transfer functions during the animation, and it uses the gradient when one of them does.
  TransferFunction codingTransferFunction(std::size_t i) const;
  // Modality i's region in its index space, as the casters test it; nullptr when it is not clipped.
  std::shared_ptr<const SampleRegion> sampleRegion(std::size_t i) const;
};

}  // namespace tvcast
