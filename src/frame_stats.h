#pragma once
#include <cstdint>

namespace tvcast {

struct FrameStats {
  int frame = 0;
  double seconds = 0.0;
  std::int64_t raysCast = 0;     // rays that took at least one sample
  std::int64_t raysMissed = 0;   // rays outside the volume or with an empty sampling interval
  std::int64_t samples = 0;      // samples taken (interpolated and classified)
  FrameStats& operator+=(const FrameStats& o) {
    raysCast += o.raysCast;
    raysMissed += o.raysMissed;
    samples += o.samples;
    return *this;
  }
};

}  // namespace tvcast
