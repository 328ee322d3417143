#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "atlas_labels.h"
#include "core/sequence.h"

namespace tvcast {

// A SIMULATED dynamic brain SPECT or PET study (no patient data): each region of a label atlas gets
// a perfusion tracer's time-activity curve, uptake then wash-out, a lesion region in one
// hemisphere gets reduced uptake, the activity is sampled onto a coarser grid that is rotated and
// shifted against the atlas (a real non-aligned transform), blurred by the scanner's point-spread
// function, quantized to counts, and optionally given Poisson noise from a seed.
struct TracerSimulation {
  enum class Kind { SPECT, PET } kind = Kind::SPECT;
  int frames = 12;
  int size = 64;               // voxels per axis of the simulated grid
  double spacing_mm = 3.5;
  double fwhm_mm = 10.0;        // point-spread function
  double rotation_deg = 8.0;    // about the axis below, against the atlas
  glm::dvec3 rotationAxis{0.3, 0.2, 1.0};
  glm::dvec3 shift_mm{6.0, -4.0, 5.0};
  std::string lesion = "Temporal_*_L";  // regions (glob) with reduced uptake
  double lesionUptake = 0.45;           // relative to normal
  double peakCounts = 3000.0;           // counts per voxel at the highest activity
  bool noise = false;
  std::uint32_t seed = 1;

  // Frame start times and durations (seconds): short frames during uptake, longer later.
  std::vector<FrameTiming> timing() const;
  // Relative activity of a region at time t (s): uptake (1 - e^{-t/tin}) times wash-out e^{-t/tout}.
  double activity(const std::string& region, double t_s) const;

  // The simulated frames (uint16 counts) on the simulated grid; `atlas` is the label volume.
  Sequence run(const Volume& atlas, const AtlasLabels& labels) const;
};

// Runs the simulation and writes a 4D NIfTI file with a BIDS sidecar (name.json: FrameTimesStart,
// FrameDuration, and a note that the data is simulated).
void writeSimulation(const std::filesystem::path& out, const TracerSimulation& sim, const Volume& atlas,
                     const AtlasLabels& labels);

}  // namespace tvcast
