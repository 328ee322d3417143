#include "frame_stats.h"

namespace tvcast {

nlohmann::json toJson(const FrameStats& f) {
  return {{"frame", f.frame},
          {"seconds", f.seconds},
          {"rays_cast", f.raysCast},
          {"rays_missed", f.raysMissed},
          {"rays_unchanged", f.raysUnchanged},
          {"samples", f.samples},
          {"tbuffer_bytes", f.tbufferBytes}};
}

}  // namespace tvcast
