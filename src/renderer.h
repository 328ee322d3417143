#pragma once
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "camera.h"
#include "cell_grid.h"
#include "frame_stats.h"
#include "fusion.h"
#include "image.h"
#include "render_settings.h"
#include "sequence.h"
#include "transfer_function.h"
#include "trl.h"

namespace tvcast {

using FrameSink = std::function<void(int frame, const Image& image, const FrameStats& stats)>;

// `sink`, with each frame's seconds replaced by the wall-clock time since the frame before was
// handed on (the first frame: since `start`, when render() is called), outside the sink. So the
// frames' seconds add up to all the time render() takes: the set-up it does before its first
// frame (the T-Buffer, for instance) counts in the first frame.
FrameSink wallClockFrames(const FrameSink& sink, std::chrono::steady_clock::time_point start);

// One of the paper's methods, set up for one view of a study's modalities.
class Renderer {
 public:
  virtual ~Renderer() = default;
  // The method's own pre-processing (temporal boxes, cell activity, the SL2 per-view pass).
  virtual void preprocess() = 0;
  // Renders frames first..last (inclusive) in order, handing each to `sink`.
  virtual void render(int first, int last, const FrameSink& sink) = 0;

  // With a mask, every frame handed to the sink comes with the mask holding one byte per pixel
  // (row-major): 1 for the rays cast at that frame, 0 for the others (the benchmark's accounting).
  void recordCasts(std::vector<std::uint8_t>* mask) { castMask_ = mask; }

 protected:
  void beginCasts(std::size_t pixels) const {
    if (castMask_) castMask_->assign(pixels, 0);
  }
  void markCast(std::size_t pixel) const {
    if (castMask_) (*castMask_)[pixel] = 1;
  }

 private:
  std::vector<std::uint8_t>* castMask_ = nullptr;
};

// The data every method renders for one modality: its TRL (a static modality's has one frame),
// the decoded frames brute force reads, its transfer function and the cells of its grid inside the
// study's region (nullptr: no region).
struct ModalityData {
  std::shared_ptr<Trl> trl;
  Sequence decoded;
  TransferFunction tf;
  std::shared_ptr<const CellGrid> region;
};

// `inside`: per voxel of the grid, 1 inside the study's region for this modality (nullptr: all).
// spanFrames > 0: the TRL restarts at every time span's first frame (Trl::build), so the frames
// are those of an out-of-core store with spans of that length.
ModalityData makeModalityData(const Sequence& raw, const TransferFunction& tf, double tolerance = 0.0,
                              const std::vector<std::uint8_t>* inside = nullptr, int spanFrames = 0);

// The modalities of a study, each on its own grid, and how their samples fuse.
struct Scene {
  std::vector<ModalityData> modalities;
  FusionMode fusion = FusionMode::Overlay;

  // The study's frames: those of its time-varying modalities (1 when all are static).
  int frames() const;
  // Throws std::invalid_argument unless there are 1..kMaxModalities modalities and every
  // time-varying one has the same number of frames.
  void check() const;
};

std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const Camera& camera, const RenderSettings& settings);
// A scene of one modality.
std::unique_ptr<Renderer> makeRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& settings);

}  // namespace tvcast
