#pragma once
#include <filesystem>

namespace tvcast {

// Reads a NIfTI-1 file's voxel data once (through zlib, so .nii and .nii.gz alike) and refuses,
// naming the file: a header that is not NIfTI-1, voxel data shorter than the header promises
// (a truncated file), a corrupt compressed stream, and NaN or infinite float voxels. ITK would
// silently read such files (it zero-fills, and maps NaN to 0), so this runs before it.
// Returns the seconds per unit of pixdim[4], from the header's xyzt_units (seconds when unset).
double checkNiftiData(const std::filesystem::path& file);

}  // namespace tvcast
