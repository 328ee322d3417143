#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/sequence.h"
#include "frame_window.h"

namespace tvcast {

// What a NIfTI header says, read before any voxel is allocated.
struct NiftiHeader {
  Dims dims;
  int frames = 1;
  glm::dmat4 worldFromIndex{1.0};  // LPS mm, exactly as ITK reports origin, spacing, direction
  double timeStep_s = 1.0;          // pixdim[4] when the file is 4D (else 1), in the header's time units
  std::string componentType;        // as ITK names it (e.g. "short", "float"), after ITK's rescale
  bool uint8File = false;           // the stored values are unsigned bytes
  bool integerFile = false;         // the stored values are integers
};

// holdBytes for loaders: keep every frame in memory.
inline constexpr std::size_t kHoldAll = ~std::size_t(0);

// Reads the header of a .nii or .nii.gz through ITK; throws InputError naming the file.
NiftiHeader readNiftiHeader(const std::filesystem::path& file);

// Loads a 3D or 4D NIfTI file as a sequence (3D: one frame) through ITK, converting at the
// boundary to the core's plain grids. Voxel type rule, after ITK applies scl_slope/scl_inter:
//  - uint8 data stays uint8;
//  - other integer data whose values all lie in [0, 65535] becomes uint16;
//  - everything else (negative or fractional values, floats) becomes float32.
// NaN or infinite voxels are refused with an error (never passed to the caster).
// Frame timing: a BIDS sidecar (same name, .json) with FrameTimesStart and FrameDuration (PET), or
// with RepetitionTime (BOLD: frame f at f * TR, lasting TR), when present, else the NIfTI time step; the sidecar's "Units" (a string) is the sequence's units().
// `memoryLimit` (bytes) refuses absurd sizes before allocating.
// A 4D file whose voxels as floats exceed `holdBytes` is streamed: a first pass reads it in chunks
// of frames (at most holdBytes each) for the value range and the voxel type, and the sequence
// then reads a chunk of frames when a frame outside the chunk it keeps is asked for (ITK reads only
// those frames' part of the file), so the file is never held whole.
// `window` (a 4D file only): only the window's frames are read (held or streamed as above); the
// voxel type and value range are those of the whole file, from window->combine; reading another
// frame throws.
Sequence loadNifti(const std::filesystem::path& file, std::size_t memoryLimit,
                   std::size_t holdBytes = kHoldAll, const FrameWindow* window = nullptr);

// The frame timing a BIDS sidecar's JSON `j` gives for `frames` frames: FrameTimesStart with
// FrameDuration (PET), else RepetitionTime (BOLD: frame f at f * TR, lasting TR); nullopt when it
// gives neither. Throws InputError naming `sidecar` and the field when they do not fit the frames.
std::optional<std::vector<FrameTiming>> sidecarFrameTiming(const std::filesystem::path& sidecar, const nlohmann::json& j,
                                                           int frames);

// A list of 3D NIfTI files as the frames of one sequence; all must share dims and geometry.
// Beyond `holdBytes` of float voxels in all, each frame's file is read when the frame is asked for.
// `window`: only the files of the frames it keeps and scans are read (as loadNifti's).
Sequence loadNiftiFrames(const std::vector<std::filesystem::path>& files, std::size_t memoryLimit,
                         std::size_t holdBytes = kHoldAll, const FrameWindow* window = nullptr);

}  // namespace tvcast
