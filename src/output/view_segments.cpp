#include "output/view_segments.h"
#include "render/renderer_factory.h"

#include <chrono>
#include <glm/gtc/matrix_transform.hpp>

namespace tvcast {

Camera orbitCamera(const Camera& c, double degrees) {
  if (degrees == 0.0) return c;
  const glm::dmat4 r = glm::rotate(glm::dmat4(1.0), glm::radians(degrees), glm::normalize(c.up));
  Camera out = c;
  out.eye = c.center + glm::dvec3(r * glm::dvec4(c.eye - c.center, 0.0));
  return out;
}

std::vector<ViewSegment> viewSegments(const LoadedStudy& study, const Camera& camera, int first, int last) {
  const double orbit = study.study.camera.orbitDegPerFrame;
  std::vector<ViewSegment> out;
  for (int t = first; t <= last; ++t) {
    const bool cut = t == first || orbit != 0.0 || study.transferFunctionsAt(t) != study.transferFunctionsAt(t - 1);
    if (cut) out.push_back({t, t, orbitCamera(camera, orbit * t), study.transferFunctionsAt(t)});
    else out.back().last = t;
  }
  return out;
}

Scene withTransferFunctions(const Scene& scene, const std::vector<TransferFunction>& tfs) {
  Scene s = scene;
  for (std::size_t i = 0; i < s.modalities.size() && i < tfs.size(); ++i) s.modalities[i].tf = tfs[i];
  return s;
}

void renderSegments(const Scene& scene, const std::vector<ViewSegment>& segments, const RenderSettings& settings,
                    const FrameSink& sink, double& preprocess_s, std::vector<std::uint8_t>* casts) {
  using Clock = std::chrono::steady_clock;
  for (const ViewSegment& seg : segments) {
    RenderSettings rs = settings;
    if (seg.first == seg.last && segments.size() > 1) rs.method = Method::BfSl1;
    const auto t0 = Clock::now();
    auto renderer = makeRenderer(withTransferFunctions(scene, seg.tfs), seg.camera, rs);
    renderer->recordCasts(casts);
    renderer->preprocess();
    const auto t1 = Clock::now();
    preprocess_s += std::chrono::duration<double>(t1 - t0).count();
    renderer->render(seg.first, seg.last, wallClockFrames(sink, t1));
  }
}

}  // namespace tvcast
