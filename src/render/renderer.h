#pragma once
#include <chrono>
#include <functional>
#include <cstdint>
#include <vector>

#include "core/image.h"
#include "render/frame_stats.h"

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

}  // namespace tvcast
