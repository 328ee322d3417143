#pragma once
#include <string>

#include "render/compositing.h"
#include "render/sampler.h"

namespace tvcast {

enum class Method { BfSl1, BfSl2, CohSl1, CohSl2, CohSl3, Simul };
inline constexpr Method kAllMethods[] = {Method::BfSl1, Method::BfSl2, Method::CohSl1,
                                         Method::CohSl2, Method::CohSl3, Method::Simul};
std::string toString(Method m);
// Parses "bf-sl1", "bf-sl2", "coh-sl1", "coh-sl2", "coh-sl3", "simul"; false on an unknown name.
bool parseMethod(const std::string& s, Method& out);

struct RenderSettings {
  Method method = Method::BfSl1;
  double step_mm = 1.0;          // constant sampling step along every ray, world mm
  float maxOpacity = 0.98f;      // early ray termination once accumulated opacity >= this
  Interpolation interpolation = Interpolation::Trilinear;
  int threads = 0;               // 0: all hardware threads
  int tileSize = 16;             // pixels per tile side for the dynamic scheduler
  // Each pixel's sample lattice starts at a fraction of a step of its own (latticeOffset,
  // index_ray.h), so the sample shells around the eye do not cut iso-surfaces in rings; false:
  // every lattice at t = 0.
  bool jitter = true;
  // Emission-absorption, or MIP: the colour of the maximum of the classified samples' values (no
  // early termination; opacities as the transfer function gives them per opacity unit, not
  // corrected for the step).
  Compositing compositing = Compositing::Emission;
};

// The step a modality's classifier corrects opacity for: the sampling step, or under MIP the
// transfer function's opacity unit (no correction).
inline double classifierStep(const RenderSettings& s, double opacityUnit_mm) {
  return s.compositing == Compositing::Mip ? opacityUnit_mm : s.step_mm;
}

}  // namespace tvcast
