#include "render/renderer_factory.h"

#include "render/brute_force_renderer.h"
#include "render/coherent_renderer.h"
#include "render/simul_renderer.h"

namespace tvcast {

std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const Camera& camera, const RenderSettings& s,
                                       ActivityCache* cache) {
  switch (s.method) {
    case Method::BfSl1:
    case Method::BfSl2: return std::make_unique<BruteForceRenderer>(scene, camera, s);
    case Method::CohSl1:
    case Method::CohSl2:
    case Method::CohSl3: return std::make_unique<CoherentRenderer>(scene, camera, s, cache);
    case Method::Simul: return std::make_unique<SimulRenderer>(scene, camera, s, cache);
  }
  return nullptr;
}

std::unique_ptr<Renderer> makeRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& s) {
  Scene scene;
  scene.modalities.push_back(data);
  return makeRenderer(scene, camera, s);
}

}  // namespace tvcast
