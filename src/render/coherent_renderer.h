#pragma once
#include <vector>

#include "render/coherent_model.h"
#include "render/t_buffer.h"
#include "render/tile_stats.h"

namespace tvcast {

// The paper's frame-to-frame coherent algorithm (section 5.1): at each frame only the rays whose
// T-Buffer entry is due are cast; the others keep their colour. Each ray has an interval list, one
// sample range per modality. Space leaping:
//  Coh-SL1: each modality's range is the ray's intersection with its temporal bounding box;
//  Coh-SL2: a per-view pre-pass gives each modality's range the samples between its first and last
//           sample in a cell active at some frame;
//  Coh-SL3: the ranges start as SL1's and are refined at every cast to the samples whose cell is
//           still active at some later frame; inside them, bricks never relevant again are leapt.
// All three skip the samples of cells that are inactive from the current frame on (the paper's
// "empty and non-selected samples are skipped along these rays"), and a recast resumes at the first
// sample predicted to change, from the colour accumulated before it (the samples before it are
// the same as at the last cast).
class CoherentRenderer : public Renderer {
 public:
  // With `cache`, the cell activity and brick grids are taken from it or left in it (ActivityCache).
  CoherentRenderer(const Scene& scene, const Camera& camera, const RenderSettings& settings, ActivityCache* cache = nullptr);
  void preprocess() override;
  void render(int first, int last, const FrameSink& sink) override;

 private:
  void castDueRays(int t, bool plain, TBuffer& tbuf, Image& image, TileStats& tiles);

  CoherentModel model_;
  ActivityCache* cache_ = nullptr;  // bricks for Coh-SL3 only
  RenderSettings settings_;
  Footprint footprint_;                  // the pixels whose SL1 (SL2) interval list is not empty
  std::vector<SampleRange> baseRanges_;  // footprint slot s, modality m at s * modalities + m: SL1 or SL2
};

}  // namespace tvcast
