#pragma once
#include <map>
#include <string>

#include "core/sequence.h"
#include "frame_window.h"
#include "study/study.h"

namespace tvcast {

// The modality's frames from its study source, one of
//   {"phantom": "fireball" | "movingball", "size": N, "frames": F}
//   {"nifti": "file.nii.gz"}                 3D or 4D NIfTI (a BIDS sidecar gives frame times)
//   {"frames": ["f0.nii.gz", "f1.nii.gz"]}   one 3D NIfTI file per frame
//   {"dicom": "folder or file", "series": "UID or description"}   a DICOM image (series optional)
//   {"array": "name"}                        frames given in memory (`arrays`; Python's arrays)
// A file source ("nifti", "frames") may give "frame_times_s" and "frame_durations_s" (one number
// per frame, seconds) and "units", over what the file and its sidecar say.
// Paths resolve against the study file. Errors name the study file and the source's JSON path,
// or the data file and what is wrong with it.
// `window`: of a 4D "nifti" source or a "frames" list only the window's frames are read (loadNifti,
// loadNiftiFrames); the others are read whole (DICOM is one frame; phantoms make a frame when asked).
using SourceArrays = std::map<std::string, Sequence>;
Sequence loadSource(const Study& study, const ModalitySpec& modality, const SourceArrays* arrays = nullptr,
                    const FrameWindow* window = nullptr);

// A NIfTI source whose voxels (as floats) exceed this is streamed, frame chunks read when asked
// for (loadNifti): a quarter of the machine's memory, and of the study's out-of-core budget.
std::size_t sourceHoldBytes(const Study& study);

}  // namespace tvcast
