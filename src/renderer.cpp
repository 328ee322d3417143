#include "renderer.h"

#include <stdexcept>

#include "brute_force_renderer.h"
#include "coherent_renderer.h"
#include "region.h"
#include "simul_renderer.h"

namespace tvcast {

ModalityData makeModalityData(const Sequence& raw, const TransferFunction& tf, double tolerance,
                              const std::vector<std::uint8_t>* inside, int spanFrames) {
  auto trl = std::make_shared<Trl>(Trl::build(raw, tf, tolerance, inside, spanFrames));
  Sequence decoded = Trl::decodedSequence(trl, raw.name());
  decoded.setValueRange(raw.valueRange());  // decoded values are raw values
  std::shared_ptr<const CellGrid> region;
  if (inside) region = std::make_shared<const CellGrid>(cellsInside(*inside, raw.dims()));
  return {trl, decoded, tf, region};
}

FrameSink wallClockFrames(const FrameSink& sink, std::chrono::steady_clock::time_point start) {
  return [sink, since = start](int frame, const Image& image, const FrameStats& stats) mutable {
    FrameStats timed = stats;
    timed.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
    sink(frame, image, timed);
    since = std::chrono::steady_clock::now();
  };
}

int Scene::frames() const {
  int f = 1;
  for (const auto& m : modalities) f = std::max(f, m.trl->frames());
  return f;
}

void Scene::check() const {
  if (modalities.empty() || modalities.size() > std::size_t(kMaxModalities))
    throw std::invalid_argument("a study has 1 to " + std::to_string(kMaxModalities) + " modalities, not " +
                                std::to_string(modalities.size()));
  const int f = frames();
  for (const auto& m : modalities)
    if (m.trl->frames() != 1 && m.trl->frames() != f)
      throw std::invalid_argument("modality '" + m.decoded.name() + "' has " + std::to_string(m.trl->frames()) +
                                  " frames, another has " + std::to_string(f) +
                                  ": the time-varying modalities of a study must have the same frames");
}

std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const Camera& camera, const RenderSettings& s) {
  switch (s.method) {
    case Method::BfSl1:
    case Method::BfSl2: return std::make_unique<BruteForceRenderer>(scene, camera, s);
    case Method::CohSl1:
    case Method::CohSl2:
    case Method::CohSl3: return std::make_unique<CoherentRenderer>(scene, camera, s);
    case Method::Simul: return std::make_unique<SimulRenderer>(scene, camera, s);
  }
  return nullptr;
}

std::unique_ptr<Renderer> makeRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& s) {
  Scene scene;
  scene.modalities.push_back(data);
  return makeRenderer(scene, camera, s);
}

}  // namespace tvcast
