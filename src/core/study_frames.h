#pragma once
#include <string>
#include <vector>

namespace tvcast {

// The frames of a study's modalities, given each one's frame count: those of its time-varying
// modalities (1 when all are static), which must all have the same number. The one check of it for
// the loaded study, the in-core scene and the out-of-core store.
struct StudyFrames {
  int frames = 1;
  int misfit = -1;  // the first modality whose count is neither 1 nor `frames`; -1: none

  static StudyFrames of(const std::vector<int>& counts) {
    StudyFrames f;
    for (const int c : counts) f.frames = c > f.frames ? c : f.frames;
    for (std::size_t i = 0; i < counts.size() && f.misfit < 0; ++i)
      if (counts[i] != 1 && counts[i] != f.frames) f.misfit = int(i);
    return f;
  }
  // Why modality `name` with `count` frames does not fit.
  std::string why(const std::string& name, int count) const {
    return "'" + name + "' has " + std::to_string(count) + " frames, another modality has " + std::to_string(frames) +
           ": the time-varying modalities of a study must have the same frames";
  }
};

}  // namespace tvcast
