#include "renderer.h"

#include "brute_force_renderer.h"
#include "coherent_renderer.h"
#include "simul_renderer.h"

namespace tvcast {

ModalityData makeModalityData(const Sequence& raw, const TransferFunction& tf, double tolerance) {
  auto trl = std::make_shared<Trl>(Trl::build(raw, tf, tolerance));
  Sequence decoded = Trl::decodedSequence(trl, raw.name());
  decoded.setValueRange(raw.valueRange());  // decoded values are raw values
  return {trl, decoded, tf};
}

std::unique_ptr<Renderer> makeRenderer(const ModalityData& data, const Camera& camera, const RenderSettings& s) {
  switch (s.method) {
    case Method::BfSl1:
    case Method::BfSl2: return std::make_unique<BruteForceRenderer>(data.decoded, data.tf, camera, s);
    case Method::CohSl1:
    case Method::CohSl2:
    case Method::CohSl3: return std::make_unique<CoherentRenderer>(data, camera, s);
    case Method::Simul: return std::make_unique<SimulRenderer>(data, camera, s);
  }
  return nullptr;
}

}  // namespace tvcast
