#pragma once
#include <nlohmann/json.hpp>

#include "study/loaded_study.h"

namespace tvcast {

// What `tvcast info` tells of a loaded study, as JSON: per modality its geometry (dims, voxel
// type, spacing in mm, origin in LPS mm, direction cosines as rows), frames with their times, value
// range over all frames, the region's share of cells, and for a time-varying modality the TRL's
// figures (the paper's Table 1: r_sel, r_coh, r_occ; actual and Occup(TRL) bytes; the decoding
// error; the temporal boxes in voxel index space). Builds each TRL once.
nlohmann::json studyInfo(const LoadedStudy& study);

// The same as text, as `tvcast info` prints it.
std::string studyInfoText(const nlohmann::json& info);

}  // namespace tvcast
