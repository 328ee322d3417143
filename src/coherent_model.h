#pragma once
#include <memory>
#include <optional>

#include "brick_grid.h"
#include "cell_activity.h"
#include "renderer.h"
#include "view_rays.h"

namespace tvcast {

// What the TRL-based methods (Coh-SL1/2/3, Simul) share for one view of one modality: the TRL,
// the classifier, the view's rays, the SL1 sample box, the cell activity and the brick grid.
struct CoherentModel {
  CoherentModel(const ModalityData& data, const Camera& camera, const RenderSettings& settings);

  // The method's pre-processing: sample box, cell activity and, with `withBricks`, brick grid.
  void prepare(bool withBricks);
  bool prepared() const { return activity.frames == trl->frames(); }

  std::shared_ptr<Trl> trl;
  Classifier classifier;
  ViewRays view;
  std::optional<Box> sampleBox;
  CellActivity activity;
  BrickGrid bricks;
};

}  // namespace tvcast
