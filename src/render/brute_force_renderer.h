#pragma once
#include <memory>
#include <vector>

#include "core/camera.h"
#include "render/render_settings.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/temporal_summary.h"
#include "render/view_rays.h"

namespace tvcast {

// The paper's reference methods: every frame cast from scratch, every modality of the study
// sampled in its own index space over the ray's interval list.
// BF-SL1 samples each modality inside the temporal bounding box of its voxels non-empty at some
// frame; BF-SL2 adds a per-view pre-pass giving each modality the samples between its first and
// last sample in a cell that may contribute at some frame.
class BruteForceRenderer : public Renderer {
 public:
  BruteForceRenderer(const Scene& scene, const Camera& camera, const RenderSettings& settings);

  void preprocess() override;
  void render(int first, int last, const FrameSink& sink) override;
  // 0 <= frame < the scene's frames; preprocess() first. With `only` (a byte per pixel), only the
  // pixels set there are cast; the others stay transparent (the benchmark's oracle). One frame at
  // a time: the frames' voxels are read into buffers the renderer keeps.
  Image renderFrame(int frame, FrameStats& stats, const std::vector<std::uint8_t>* only = nullptr) const;

 private:
  struct Modality {
    Sequence sequence;  // decoded frames
    TransferFunction tf;
    std::shared_ptr<const CellGrid> region;
    std::shared_ptr<const SampleRegion> sampleRegion;
    Classifier classifier;
    ViewRays view;
    TemporalSummary summary;
    std::shared_ptr<const SampleShader> shader;  // nullptr: unshaded
  };
  RenderSettings settings_;
  FusionMode fusion_;
  int frames_;
  std::vector<Modality> modalities_;
  mutable std::vector<Volume> frameBuffers_;  // per modality, the frame being rendered (static: frame 0)
  std::vector<SampleRange> sl2Ranges_;  // BF-SL2: pixel p, modality m at p * modalities + m
  bool prepared_ = false;
};

}  // namespace tvcast
