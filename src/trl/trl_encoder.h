#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trl/trl.h"

namespace tvcast {

// Builds a Trl from frames handed over one at a time, in order (Trl::build reads a Sequence this
// way; the out-of-core store feeds many block encoders from one read of each frame). Holds the
// decoded frame being coded, one class byte per voxel and the coded changes, never the frames.
class TrlEncoder {
 public:
  // `inside` (optional, layout.dims.count() bytes, copied): 1 inside the region; spanFrames as in
  // Trl::build; `threads` (0: all cores) share a large grid's voxels, the result is the same for
  // any number. wholeGrid: the one TRL of an in-core grid (Trl::build), whose voxel values take
  // huge pages from a quarter of one on whatever the rounding costs (the out-of-core store's many
  // block encoders keep the allocator's rule). Throws std::invalid_argument for more than
  // Trl::kMaxFrames frames or 2^32 voxels.
  TrlEncoder(std::string name, const GridLayout& layout, int frames, const TransferFunction& tf,
             double tolerance = 0.0, const std::uint8_t* inside = nullptr, int spanFrames = 0, int threads = 0,
             bool wholeGrid = false);
  ~TrlEncoder();
  TrlEncoder(TrlEncoder&&) noexcept;
  TrlEncoder& operator=(TrlEncoder&&) noexcept;

  // The next frame; its dims and voxel type must be the layout's.
  void add(const Volume& frame);
  // The same from raw voxels of the layout's type (dims.count() of them, x fastest).
  void add(const void* voxels);
  int framesAdded() const;
  // After every frame was added: the TRL, cursors at frame 0.
  Trl finish();

  struct State;

 private:
  std::unique_ptr<State> state_;
};

}  // namespace tvcast
