#include "output/view_segments.h"
#include "render/brute_force_renderer.h"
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
  // One-frame segments: one brute-force renderer for as long as the transfer functions stay, its
  // temporal summary kept and only its view made again.
  std::unique_ptr<BruteForceRenderer> single;
  ActivityCache activities;  // the TRL methods' cell activity per transfer function
  const std::vector<TransferFunction>* singleTfs = nullptr;
  for (const ViewSegment& seg : segments) {
    const auto t0 = Clock::now();
    std::unique_ptr<Renderer> owned;
    Renderer* renderer = nullptr;
    if (seg.first == seg.last && segments.size() > 1) {
      if (single && *singleTfs == seg.tfs) {
        single->setCamera(seg.camera);
      } else {
        RenderSettings rs = settings;
        rs.method = Method::BfSl1;
        single = std::make_unique<BruteForceRenderer>(withTransferFunctions(scene, seg.tfs), seg.camera, rs);
        // The TRL methods leap what is inactive at the frame; brute force stays the reference.
        single->leapFrameBricks(settings.method != Method::BfSl1 && settings.method != Method::BfSl2);
        single->preprocess();
        singleTfs = &seg.tfs;
      }
      renderer = single.get();
    } else {
      owned = makeRenderer(withTransferFunctions(scene, seg.tfs), seg.camera, settings, &activities);
      owned->preprocess();
      renderer = owned.get();
    }
    renderer->recordCasts(casts);
    const auto t1 = Clock::now();
    preprocess_s += std::chrono::duration<double>(t1 - t0).count();
    renderer->render(seg.first, seg.last, wallClockFrames(sink, t1));
  }
}

}  // namespace tvcast
