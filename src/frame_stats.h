#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>

namespace tvcast {

struct FrameStats {
  int frame = 0;
  double seconds = 0.0;
  std::int64_t raysCast = 0;       // rays cast at this frame
  std::int64_t raysMissed = 0;     // rays skipped: outside the volume, or an empty sampling interval
  std::int64_t raysUnchanged = 0;  // rays skipped: predicted unchanged since their last cast
  std::int64_t samples = 0;        // samples taken (interpolated and classified)
  std::int64_t tbufferBytes = 0;   // size of the T-Buffer (coherent frame-to-frame methods)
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
