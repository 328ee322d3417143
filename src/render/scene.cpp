#include "render/scene.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "core/memory.h"
#include "core/study_frames.h"

namespace tvcast {

ModalityData makeModalityData(const Sequence& raw, const TransferFunction& tf, double tolerance,
                              std::shared_ptr<const SampleRegion> region, int spanFrames) {
  std::shared_ptr<const CellGrid> cells;
  std::vector<std::uint8_t> inside;
  if (region) {
    cells = std::make_shared<const CellGrid>(region->cells(raw.dims()));
    inside = voxelsOfCells(*cells, raw.dims());
  }
  auto trl = std::make_shared<Trl>(Trl::build(raw, tf, tolerance, region ? &inside : nullptr, spanFrames));
  releaseFreeMemory();  // the encoder's working blocks, before the pre-processing's arrays
  Sequence decoded = Trl::decodedSequence(trl, raw.name());
  decoded.setValueRange(raw.valueRange());  // decoded values are raw values
  std::shared_ptr<const GradientVolume> gradients;
  if (tf.usesGradient() && decoded.isStatic()) gradients = GradientVolume::of(decoded.frame(0), !tf.gradientOpacity.empty());
  return {trl, decoded, tf, std::move(cells), std::move(region), gradients};
}

std::unique_ptr<SampleShader> makeShader(const ModalityData& data, const Camera& camera) {
  if (!data.tf.usesGradient()) return nullptr;
  std::shared_ptr<const GradientVolume> g = data.gradients;
  const bool magnitudes = !data.tf.gradientOpacity.empty();
  if (data.decoded.isStatic() && (!g || (magnitudes && g->magnitude.empty())))
    g = GradientVolume::of(data.decoded.frame(0), magnitudes);
  return std::make_unique<SampleShader>(data.tf, data.decoded.worldFromIndex(), std::move(g), camera.basis().forward);
}

namespace {

StudyFrames framesOf(const Scene& scene) {
  std::vector<int> counts;
  for (const auto& m : scene.modalities) counts.push_back(m.trl->frames());
  return StudyFrames::of(counts);
}

}  // namespace

int Scene::frames() const { return framesOf(*this).frames; }

void Scene::check() const {
  if (modalities.empty() || modalities.size() > std::size_t(kMaxModalities))
    throw std::invalid_argument("a study has 1 to " + std::to_string(kMaxModalities) + " modalities, not " +
                                std::to_string(modalities.size()));
  const StudyFrames f = framesOf(*this);
  if (f.misfit >= 0) {
    const ModalityData& m = modalities[std::size_t(f.misfit)];
    throw std::invalid_argument("modality " + f.why(m.decoded.name(), m.trl->frames()));
  }
}

}  // namespace tvcast
