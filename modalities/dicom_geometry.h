#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace tvcast {

// What GDCM and ITK would make up for a DICOM series, refused naming the tag (InputError): more
// than one sample per pixel (RGB, read as scalar by ITK), a PixelSpacing (0028,0030) that is not
// two positive numbers (ITK takes 1 mm), an ImageOrientationPatient (0020,0037) whose row and
// column are not perpendicular unit vectors (ITK takes the identity), slices of several
// orientations, two slices at one ImagePositionPatient (0020,0032) (ITK takes 1 mm apart), and
// slices unevenly spaced by more than 1 % (ITK takes the mean): tvcast needs a regular grid.
// `files`: one file (a multi-frame image) or a series' slices, all read safely already.
void checkDicomGeometry(const std::vector<std::filesystem::path>& files, const std::filesystem::path& where);

}  // namespace tvcast
