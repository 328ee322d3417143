#include "loaded_study.h"

#include <stdexcept>

#include "json_object.h"

namespace tvcast {

int LoadedStudy::frames() const {
  int f = 1;
  for (const auto& s : sequences) f = std::max(f, s.frameCount());
  return f;
}

Scene LoadedStudy::makeScene(double toleranceFraction) const {
  Scene scene;
  scene.fusion = study.fusion;
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const Sequence& s = sequences[i];
    if (s.frameCount() != 1 && s.frameCount() != frames())
      throw InputError(study.file.string() + ": /modalities/" + std::to_string(i) + ": '" + study.modalities[i].name +
                       "' has " + std::to_string(s.frameCount()) + " frames, another modality has " +
                       std::to_string(frames()) + ": the time-varying modalities of a study must have the same frames");
    const Region* region = i < regions.size() ? regions[i].get() : nullptr;
    const ValueRange range = s.valueRange();
    const double tolerance = toleranceFraction * (range.hi - range.lo);
    if (region) {
      const std::vector<std::uint8_t> inside = voxelsInside(*region, s.layout());
      scene.modalities.push_back(makeModalityData(s, tfs[i], tolerance, &inside));
    } else {
      scene.modalities.push_back(makeModalityData(s, tfs[i], tolerance));
    }
  }
  scene.check();
  return scene;
}

}  // namespace tvcast
