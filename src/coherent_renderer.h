#pragma once
#include <optional>

#include "coherent_model.h"
#include "t_buffer.h"

namespace tvcast {

// The paper's frame-to-frame coherent algorithm (section 5.1): at each frame only the rays whose
// T-Buffer entry is due are cast; the others keep their colour. Space leaping:
//  Coh-SL1: each ray's interval is its intersection with the temporal bounding box;
//  Coh-SL2: a per-view pre-pass gives each ray the samples between its first and last sample in a
//           cell active at some frame;
//  Coh-SL3: the interval starts as SL1's and is refined at every cast to the samples whose cell is
//           still active at some later frame; inside it, bricks never relevant again are leapt over.
// All three skip the samples of cells that are inactive from the current frame on (the paper's
// "empty and non-selected samples are skipped along these rays"), and a recast resumes at the first
// sample predicted to change, from the colour accumulated before it (the samples before it are
// the same as at the last cast).
class CoherentRenderer : public Renderer {
 public:
  CoherentRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& settings);
  void preprocess() override;
  void render(int first, int last, const FrameSink& sink) override;

 private:
  CoherentModel model_;  // bricks for Coh-SL3 only
  RenderSettings settings_;
  std::vector<SampleRange> baseIntervals_;  // per pixel: SL1 or SL2
};

}  // namespace tvcast
