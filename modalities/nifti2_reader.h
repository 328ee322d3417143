#pragma once
#include <glm/glm.hpp>

#include <filesystem>
#include <vector>

#include "nifti_data_check.h"

namespace tvcast {

// NIfTI-2 (540-byte header) read by tvcast itself: Debian 12's ITK 5.2 reads NIfTI-1 only. The
// header has been checked (readNiftiRawHeader). Geometry by the NIfTI rules as nibabel applies
// them: the sform when sform_code > 0, else the qform when qform_code > 0, else pixdim alone; RAS
// turned to LPS as ITK does. Voxels: the NIfTI scalar types, scl_slope / scl_inter applied as
// ITK applies them.
glm::dmat4 nifti2WorldFromIndex(const NiftiRawHeader& h);

// Frames f0 .. f0+n-1 (x fastest, frame after frame) as floats; InputError naming the file when
// the datatype is not a scalar one tvcast reads or the file is cut short.
std::vector<float> readNifti2Frames(const std::filesystem::path& file, const NiftiRawHeader& h, int f0, int n);

// Whether the stored voxels are integers, and unsigned bytes.
bool nifti2IntegerType(const NiftiRawHeader& h);
bool nifti2ByteType(const NiftiRawHeader& h);

}  // namespace tvcast
