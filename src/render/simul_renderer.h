#pragma once
#include <optional>

#include "render/coherent_model.h"

namespace tvcast {

// The paper's simultaneous algorithm (section 5.2): every ray is cast through all frames at once,
// without a T-Buffer. A ray starts as one span of frames sharing one accumulated colour. At each
// sample, a relevant change of the sample's cell at frame tau splits the span: the frames before
// tau go on, and the frames from tau on continue later from this very sample with the colour
// accumulated so far (every earlier sample is the same for them). Spans end at early
// termination, and their colour is copied to all their frames. Samples in cells inactive at
// every frame of the span are skipped, and bricks of them leapt over.
//
// Continuations are run frame by frame, so each frame's volume is visited once, in the order of the
// TRL's cursor; the result equals a recast of every ray at every frame where it is predicted to
// change, bit for bit.
class SimulRenderer : public Renderer {
 public:
  // With `cache`, the cell activity and brick grids are taken from it or left in it (ActivityCache).
  SimulRenderer(const Scene& scene, const Camera& camera, const RenderSettings& settings, ActivityCache* cache = nullptr);
  void preprocess() override;
  // Runs the spans frame by frame, handing each frame to `sink` as soon as it is final.
  void render(int first, int last, const FrameSink& sink) override;

 private:
  // Every frame cast in full without prediction (when most cells change at most frames).
  void renderPlain(int first, int last, const FrameSink& sink);
  CoherentModel model_;
  ActivityCache* cache_ = nullptr;
  RenderSettings settings_;
};

}  // namespace tvcast
