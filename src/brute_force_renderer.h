#pragma once
#include <vector>

#include "renderer.h"
#include "temporal_summary.h"
#include "view_rays.h"

namespace tvcast {

// The paper's reference methods: every frame cast from scratch.
// BF-SL1 samples each ray inside the temporal bounding box of the voxels non-empty at some frame;
// BF-SL2 adds a per-view pre-pass giving each ray the samples between its first and last sample
// in a cell that may contribute at some frame.
class BruteForceRenderer : public Renderer {
 public:
  BruteForceRenderer(const Sequence& sequence, const TransferFunction& tf, const Camera& camera,
                     const RenderSettings& settings);

  void preprocess() override;
  void render(int first, int last, const FrameSink& sink) override;
  // 0 <= frame < sequence.frameCount(); preprocess() first.
  Image renderFrame(int frame, FrameStats& stats) const;

 private:
  const Sequence& sequence_;
  TransferFunction tf_;
  RenderSettings settings_;
  Classifier classifier_;
  ViewRays view_;
  TemporalSummary summary_;
  std::vector<SampleRange> sl2Ranges_;  // per pixel, BF-SL2 only
  bool prepared_ = false;
};

// The classifier of a modality: uint8 tabulated on its 256 values, others over the value range.
Classifier makeClassifier(const Sequence& sequence, const TransferFunction& tf, double step_mm);

}  // namespace tvcast
