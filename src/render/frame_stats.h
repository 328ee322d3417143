#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>

namespace tvcast {

struct FrameStats {
  int frame = 0;
  double seconds = 0.0;
  // Of `seconds`: bringing the data to this frame before any ray is cast (the coherent methods:
  // the TRL's cursors and the cell activity; brute force: decoding the frame and its bricks). Out
  // of core 0: there the blocks step as they are rendered.
  double stepSeconds = 0.0;
  std::int64_t raysCast = 0;       // rays cast at this frame
  std::int64_t raysMissed = 0;     // rays skipped: outside the volume, or an empty sampling interval
  std::int64_t raysUnchanged = 0;  // rays skipped: predicted unchanged since their last cast
  std::int64_t samples = 0;        // samples taken (interpolated and classified)
  std::int64_t tbufferBytes = 0;   // size of the T-Buffer (coherent frame-to-frame methods)
  // Out-of-core rendering (-1: rendered in core): blocks (units of blocks of every modality)
  // rendered, skipped because every pixel of their footprint was opaque, skipped because none of
  // their pixels was due; block files read and their bytes; resident bytes at the frame's end.
  std::int64_t blocksRendered = -1, blocksSkippedOpaque = 0, blocksSkippedUnchanged = 0;
  std::int64_t blocksEmpty = 0;  // blocks of rendered units left unread: nothing in them is non-empty
  std::int64_t blocksRead = 0, bytesRead = 0, residentBytes = 0;
  std::int64_t blockCopies = 0;  // Simul: frames of blocks that several units share kept as copies
  FrameStats& operator+=(const FrameStats& o) {
    raysCast += o.raysCast;
    raysMissed += o.raysMissed;
    raysUnchanged += o.raysUnchanged;
    samples += o.samples;
    return *this;
  }
};

// The per-frame record of --stats and bench JSON.
nlohmann::json toJson(const FrameStats& f);

}  // namespace tvcast
