#include "render/renderer.h"

#include "core/seconds_since.h"

namespace tvcast {

FrameSink wallClockFrames(const FrameSink& sink, std::chrono::steady_clock::time_point start) {
  return [sink, since = start](int frame, const Image& image, const FrameStats& stats) mutable {
    FrameStats timed = stats;
    timed.seconds = secondsSince(since);
    sink(frame, image, timed);
    since = std::chrono::steady_clock::now();
  };
}

}  // namespace tvcast
