#pragma once
#include <filesystem>

#include "study/loaded_study.h"

namespace tvcast {

// Writes what a peer renderer needs to render the same animation: per modality its raw frames
// (DIR/<modality>_frame_NNNN.raw, voxels x fastest, native byte order) and DIR/export.json with
// the grids (dims, voxel type, worldFromIndex), the transfer functions tabulated over each value
// range (opacity before step correction and colour, selection and empty threshold applied), the
// camera fitted as tvcast fits it, the step and the image size. Written to a staging folder and
// moved into place: nothing half-written is left behind.
void exportStudy(const LoadedStudy& study, const std::filesystem::path& dir);

}  // namespace tvcast
