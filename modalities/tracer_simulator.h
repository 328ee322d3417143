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
// hemisphere gets reduced uptake (interictal hypoperfusion) and a focus within it a transient
// hyperperfusion that rises and fades during the acquisition (an ictal focus), the activity is sampled onto a coarser grid that is rotated and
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
  std::string focus = "Temporal_Pole_*_L";  // regions (glob) with a transient hyperperfusion; "": none
  double focusGain = 1.6;                   // extra activity at its peak, relative to normal uptake
  // When the focus peaks and how long it lasts (s, the Gaussian's centre and sigma): SPECT's and
  // PET's defaults put it in the middle of their acquisitions.
  double focusPeak_s = -1.0, focusWidth_s = -1.0;  // < 0: the kind's default
  double peakCounts = 3000.0;           // counts per voxel at the highest activity
  bool noise = false;
  std::uint32_t seed = 1;

  // Frame start times and durations (seconds): short frames during uptake, longer later.
  std::vector<FrameTiming> timing() const;
  // Relative activity of a region at time t (s): uptake (1 - e^{-t/tin}) times wash-out e^{-t/tout},
  // plus in the focus focusGain * exp(-(t - peak)^2 / (2 width^2)) once the tracer is in.
  double activity(const std::string& region, double t_s) const;

  // The simulated frames (uint16 counts) on the simulated grid; `atlas` is the label volume.
  Sequence run(const Volume& atlas, const AtlasLabels& labels) const;
};

// Runs the simulation and writes a 4D NIfTI file with a BIDS sidecar (name.json: FrameTimesStart,
// FrameDuration, and a note that the data is simulated).
void writeSimulation(const std::filesystem::path& out, const TracerSimulation& sim, const Volume& atlas,
                     const AtlasLabels& labels);

}  // namespace tvcast
