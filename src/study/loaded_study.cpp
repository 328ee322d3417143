#include "study/loaded_study.h"

#include <algorithm>
#include <stdexcept>

#include "core/json_object.h"

namespace tvcast {

StudyFrames LoadedStudy::studyFrames() const {
  std::vector<int> counts;
  for (const auto& s : sequences) counts.push_back(s.frameCount());
  return StudyFrames::of(counts);
}

int LoadedStudy::frames() const { return studyFrames().frames; }

std::vector<TransferFunction> LoadedStudy::transferFunctionsAt(int t) const {
  std::vector<TransferFunction> out = tfs;
  for (std::size_t i = 0; i < tfChanges.size() && i < out.size(); ++i)
    for (const auto& c : tfChanges[i])
      if (c.first <= t) out[i] = c.tf;
  return out;
}

LoadedStudy LoadedStudy::window(int first, int last) const {
  LoadedStudy w = *this;
  for (auto& s : w.sequences)
    if (!s.isStatic()) s = s.window(first, last);
  w.tfs = transferFunctionsAt(first);
  for (auto& changes : w.tfChanges) {
    std::vector<TransferFunctionChange> kept;
    for (const auto& c : changes)
      if (c.first > first && c.first <= last) kept.push_back({c.first - first, c.tf});
    changes = std::move(kept);
  }
  return w;
}

TransferFunction LoadedStudy::codingTransferFunction(std::size_t i) const {
  TransferFunction coding = tfs[i];
  if (i < tfChanges.size())
    for (const auto& c : tfChanges[i]) {
      coding.emptyThreshold = std::min(coding.emptyThreshold, c.tf.emptyThreshold);
      // Shaded at some frame: the TRL codes what the gradients read (docs/exactness.md §7).
      if (!coding.shading) coding.shading = c.tf.shading;
      if (coding.gradientOpacity.empty()) coding.gradientOpacity = c.tf.gradientOpacity;
    }
  return coding;
}

std::shared_ptr<const SampleRegion> LoadedStudy::sampleRegion(std::size_t i) const {
  const Region* region = i < regions.size() ? regions[i].get() : nullptr;
  if (!region) return nullptr;
  return region->inIndexSpace(sequences[i].worldFromIndex());
}

Scene LoadedStudy::makeScene(double toleranceFraction, int spanFrames) const {
  const StudyFrames f = studyFrames();
  if (f.misfit >= 0) {
    const std::size_t i = std::size_t(f.misfit);
    throw InputError(study.file.string() + ": /modalities/" + std::to_string(i) + ": " +
                     f.why(study.modalities[i].name, sequences[i].frameCount()));
  }
  Scene scene;
  scene.fusion = study.fusion;
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const Sequence& s = sequences[i];
    const ValueRange range = s.valueRange();
    const double tolerance = toleranceFraction * (range.hi - range.lo);
    // The TRL codes the changes of every voxel that is non-empty under any of the modality's
    // transfer functions during the animation.
    const TransferFunction coding = codingTransferFunction(i);
    scene.modalities.push_back(makeModalityData(s, coding, tolerance, sampleRegion(i), spanFrames));
    scene.modalities.back().tf = tfs[i];
  }
  scene.check();
  return scene;
}

}  // namespace tvcast
