#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>

namespace tvcast {

// The checks tvcast makes on a NIfTI-1 or NIfTI-2 file itself, because ITK would take the file
// silently with a made-up geometry or data. All errors are InputError naming the file and the
// header field.
//
// checkNiftiHeader, before ITK reads anything: the header's version (sizeof_hdr 348 or 540 and
// its magic), dims, bitpix and vox_offset, and the geometry ITK would use: pixdim[1..3] finite
// and positive where they give the voxel size (qform_code > 0, or no code at all), pixdim[4]
// finite and not negative; with qform_code > 0 a finite quaternion whose b, c, d lie in the unit
// ball and a finite qoffset; with sform_code > 0 finite srow_x/y/z whose axes are neither
// singular nor sheared (ITK keeps only a rotation and spacings); codes within 0..5.
struct NiftiRawHeader {
  int version = 1;             // 1: 348-byte header, 2: 540-byte header
  bool swap = false;           // the file's byte order is not this machine's
  std::size_t headerBytes = 348;
  std::int64_t dim[8] = {};
  int datatype = 0, bitpix = 0;
  double voxOffset = 0;
  double pixdim[8] = {};
  int qformCode = 0, sformCode = 0;
  double quatern[3] = {}, qoffset[3] = {};
  double srow[3][4] = {};
  int xyztUnits = 0;
  double sclSlope = 0, sclInter = 0;
};
NiftiRawHeader readNiftiRawHeader(const std::filesystem::path& file);

// Reads the voxel data of frames firstFrame..lastFrame (default: all) once (through zlib, so .nii
// and .nii.gz alike) and refuses voxel data shorter than the header promises (ITK zero-fills it),
// a corrupt compressed stream, and NaN or infinite float voxels (ITK maps NaN to 0), naming the
// voxel and, in a 4D file, its frame. Returns the seconds per unit of pixdim[4], from the
// header's xyzt_units (seconds when unset).
double checkNiftiData(const std::filesystem::path& file, int firstFrame = 0, int lastFrame = std::numeric_limits<int>::max());

}  // namespace tvcast
