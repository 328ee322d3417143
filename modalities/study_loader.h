#pragma once
#include "study/loaded_study.h"
#include "study/region_spec.h"
#include "study/study.h"
#include "source_loader.h"

namespace tvcast {

// Reads every modality of a study (sources, registration transforms, transfer functions over the
// modality presets) and resolves its regions (reading atlases and label lists), while oneTBB sets
// itself up for the study's threads on a thread of its own (startThreads). Throws with the file
// and the JSON path on bad input; nothing is written.
// `arrays`: the frames of the study's {"array": name} sources. `window`: the frames of 4D NIfTI
// sources this process reads (tvcast-mpi; loadSource); the others cannot be read.
LoadedStudy loadStudy(const Study& study, const SourceArrays* arrays = nullptr, const FrameWindow* window = nullptr);

// A region of the study, atlases read. `studyFile` names the study in errors.
Region loadRegion(const RegionSpec& spec, const std::string& studyFile);

}  // namespace tvcast
