#pragma once
#include <glm/glm.hpp>

#include "core/volume.h"

namespace tvcast {

struct RegistrationOptions {
  bool affine = false;          // rigid (Euler 3D) otherwise
  int levels = 3;               // multi-resolution: shrink 4, 2, 1 (the last `levels` of them)
  int histogramBins = 32;       // Mattes mutual information
  double samplingRate = 0.15;   // share of fixed voxels sampled (regular grid, so deterministic)
  int iterations = 200;         // per level
  int threads = 0;              // ITK's threads for its filters (0: its default); the result does not depend on it
};

struct RegistrationResult {
  glm::dmat4 fixedToMoving{1.0};  // physical LPS mm: fixed point -> moving point (ITK convention)
  double metricBefore = 0.0;      // Mattes MI (ITK's sign: lower is better) at the initial transform
  double metricAfter = 0.0;
  int iterations = 0;
};

// Rigid or affine registration with ITK's v4 framework: Mattes mutual information, regular step
// gradient descent, multi-resolution, initialized by the images' centres of geometry.
RegistrationResult registerVolumes(const Volume& fixed, const Volume& moving, const RegistrationOptions& options);

}  // namespace tvcast
