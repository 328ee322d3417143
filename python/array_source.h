#pragma once
// A modality's frames from a numpy array: the array is pinned (kept alive, read in place) and each
// frame is converted to the core's voxel type when a renderer asks for it, so the array is never
// copied whole. pybind11 types stop in python/.
#include <pybind11/numpy.h>

#include <optional>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace tvcast::python {

// `data`: 3D (x, y, z) or 4D (x, y, z, t) numbers of any numpy integer, bool or float type, any
// strides. `affine`: 4x4, index (i, j, k) to RAS+ mm as NIfTI and nibabel give it; the sequence's
// worldFromIndex is its LPS form (diag(-1, -1, 1) * affine), as ITK reads the same file.
// Voxel type as the NIfTI loader's rule: uint8 and bool stay uint8, other integers all in
// [0, 65535] become uint16, everything else float32. `frameTimes` (s, non-decreasing) default
// 0, 1, 2, ...; `frameDurations` (s, > 0) default the gaps between the starts.
// Throws std::invalid_argument (Python's ValueError) naming the argument: wrong ndim or shape,
// NaN or infinite values, an affine that is not finite, whose last row is not [0 0 0 1] or that
// cannot place voxels in a body (singular, absurd spacing), frame times that do not fit.
Sequence sequenceFromArray(const std::string& name, const pybind11::array& data, const pybind11::array& affine,
                           const std::optional<std::vector<double>>& frameTimes,
                           const std::optional<std::vector<double>>& frameDurations);

}  // namespace tvcast::python
