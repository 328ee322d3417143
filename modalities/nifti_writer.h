#pragma once
#include <filesystem>
#include <vector>

#include "core/volume.h"

namespace tvcast {

// Writes frames of one grid as a 3D (one frame) or 4D NIfTI file through ITK, float voxels unless
// every frame is uint8 or uint16; the time step goes to pixdim[4]. Throws naming the file.
void writeNifti(const std::filesystem::path& file, const std::vector<Volume>& frames, double timeStep_s = 1.0);

}  // namespace tvcast
