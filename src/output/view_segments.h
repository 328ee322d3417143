#pragma once
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "render/render_settings.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "study/loaded_study.h"

namespace tvcast {

// A run of frames rendered with one camera and one transfer function per modality.
struct ViewSegment {
  int first = 0, last = 0;  // inclusive
  Camera camera;
  std::vector<TransferFunction> tfs;
};

// The camera at frame t of an orbiting study: the eye turned about `up` through the centre.
Camera orbitCamera(const Camera& camera, double degrees);

// Frames first..last cut where the camera orbits or a transfer function changes.
std::vector<ViewSegment> viewSegments(const LoadedStudy& study, const Camera& camera, int first, int last);

// The scene with each modality's transfer function replaced.
Scene withTransferFunctions(const Scene& scene, const std::vector<TransferFunction>& tfs);

// Renders frames first..last of `scene` with settings.method, one renderer per segment (its
// pre-processing added to preprocess_s). A segment of one frame has nothing to predict and is cast
// by BF-SL1 — the frames every method gives — by one renderer kept across such segments while the
// transfer functions stay (its temporal summary made once); for the TRL methods it leaps the
// bricks inactive at the frame (BruteForceRenderer::leapFrameBricks). With `casts`, the sink sees
// the rays cast per frame.
void renderSegments(const Scene& scene, const std::vector<ViewSegment>& segments, const RenderSettings& settings,
                    const FrameSink& sink, double& preprocess_s, std::vector<std::uint8_t>* casts = nullptr);

}  // namespace tvcast
