#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace tvcast {

struct DicomSeries {
  std::string uid;
  std::string description;  // (0008,103E)
  std::string modality;     // (0008,0060)
  std::vector<std::filesystem::path> files;  // ordered by slice position, as GDCM sorts them
};

// The image series of a DICOM folder, discovered by Series Instance UID through ITK/GDCM. Each file
// is first read whole in a child process (core/child_probe.h): one that fails or stops its process
// is left out, and said why in `skipped` ("<file>: <why>").
std::vector<DicomSeries> listDicomSeries(const std::filesystem::path& dir, std::vector<std::string>* skipped = nullptr);

// Loads a DICOM image as a one-frame sequence: a single file (multi-frame files give a 3D volume),
// or a series of a folder chosen by UID or by description (empty: the folder must hold exactly one
// series). Slices are ordered by position; geometry is ITK's (LPS mm); ITK applies Rescale Slope and
// Intercept; the stored type follows the rule of loadNifti. Errors name the file or folder: no image
// series, a non-image object (an RT structure set, say), a truncated file, an ambiguous choice.
Sequence loadDicom(const std::filesystem::path& path, const std::string& series, std::size_t memoryLimit);

// Writes a volume as a DICOM series, one file per slice (MR Image Storage, uint16 voxels, with
// position, orientation and spacing), for tests and for simulated data.
void writeDicomSeries(const std::filesystem::path& dir, const Volume& volume, const std::string& seriesUid,
                      const std::string& description);

}  // namespace tvcast
