#pragma once
#include <functional>
#include <memory>

#include "camera.h"
#include "frame_stats.h"
#include "image.h"
#include "render_settings.h"
#include "sequence.h"
#include "transfer_function.h"
#include "trl.h"

namespace tvcast {

using FrameSink = std::function<void(int frame, const Image& image, const FrameStats& stats)>;

// One of the paper's methods, set up for one view of one modality.
class Renderer {
 public:
  virtual ~Renderer() = default;
  // The method's own pre-processing (temporal box, cell activity, the SL2 per-view pass).
  virtual void preprocess() = 0;
  // Renders frames first..last (inclusive) in order, handing each to `sink`.
  virtual void render(int first, int last, const FrameSink& sink) = 0;
};

// The data every method renders: the TRL, and the decoded frames brute force reads.
struct ModalityData {
  std::shared_ptr<Trl> trl;
  Sequence decoded;
  TransferFunction tf;
};

ModalityData makeModalityData(const Sequence& raw, const TransferFunction& tf, double tolerance = 0.0);

std::unique_ptr<Renderer> makeRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& settings);

}  // namespace tvcast
