#include "render/frame_stats.h"

namespace tvcast {

nlohmann::json toJson(const FrameStats& f) {
  nlohmann::json j = {{"frame", f.frame},
          {"seconds", f.seconds},
          {"step_s", f.stepSeconds},
          {"rays_cast", f.raysCast},
          {"rays_missed", f.raysMissed},
          {"rays_unchanged", f.raysUnchanged},
          {"samples", f.samples},
          {"tbuffer_bytes", f.tbufferBytes}};
  if (f.blocksRendered >= 0) {
    j["blocks_rendered"] = f.blocksRendered;
    j["blocks_skipped_opaque"] = f.blocksSkippedOpaque;
    j["blocks_skipped_unchanged"] = f.blocksSkippedUnchanged;
    j["blocks_empty"] = f.blocksEmpty;
    j["blocks_read"] = f.blocksRead;
    j["bytes_read"] = f.bytesRead;
    j["resident_bytes"] = f.residentBytes;
    j["block_copies"] = f.blockCopies;
  }
  return j;
}

}  // namespace tvcast
