#include "coherent_model.h"

#include "brute_force_renderer.h"

namespace tvcast {

CoherentModel::CoherentModel(const ModalityData& data, const Camera& camera, const RenderSettings& settings)
    : trl(data.trl),
      classifier(makeClassifier(data.decoded, data.tf, settings.step_mm)),
      view(camera, glm::inverse(data.trl->layout().worldFromIndex), settings.step_mm) {}

void CoherentModel::prepare(bool withBricks) {
  const Box grid = gridBox(trl->dims());
  sampleBox.reset();
  if (trl->nonEmptyVoxels()) sampleBox = sampleBoxAround(*trl->nonEmptyVoxels(), grid.lo, grid.hi);
  activity = CellActivity::build(*trl, classifier);
  if (withBricks) bricks = BrickGrid::build(activity);
}

}  // namespace tvcast
