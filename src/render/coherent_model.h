#pragma once
#include <memory>
#include <optional>
#include <vector>

#include "core/camera.h"
#include "render/activity_cache.h"
#include "render/brick_grid.h"
#include "render/render_settings.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/scene_sampler.h"
#include "render/view_rays.h"
#include "trl/cell_activity.h"

namespace tvcast {

// What the TRL-based methods keep for one modality of the study in one view: its TRL, classifier,
// rays in its index space, SL1 sample box, cell activity (region applied) and brick grid.
struct CoherentModality {
  CoherentModality(const ModalityData& data, const Camera& camera, const RenderSettings& settings);

  std::shared_ptr<Trl> trl;
  std::shared_ptr<const CellGrid> region;  // cells: kCellOutside / Inside / Partial; nullptr: no region
  std::shared_ptr<const SampleRegion> sampleRegion;
  Classifier classifier;
  ViewRays view;
  std::optional<Box> sampleBox;  // index space; nullopt: never non-empty
  TransferFunction tf;
  std::shared_ptr<CellActivity> activity;  // shared with an ActivityCache when given one
  std::shared_ptr<BrickGrid> bricks;
  std::shared_ptr<const SampleShader> shader;  // nullptr: unshaded
};

// What Coh-SL1/2/3 and Simul share for one view of a study's modalities.
struct CoherentModel {
  CoherentModel(const Scene& scene, const Camera& camera, const RenderSettings& settings);

  // The method's pre-processing: sample boxes, cell activity and, with `withBricks`, brick grids
  // (a study of one frame needs no activity: its only frame is cast without prediction). With a
  // cache, the activities and grids it holds for these transfer functions are taken from it, and
  // those built are left in it.
  void prepare(bool withBricks, ActivityCache* cache = nullptr);
  bool prepared() const { return prepared_; }
  // Moves every time-varying modality's TRL and activity cursor to frame t (static ones stay).
  void seek(int t);
  // The modalities at the cursor frame, bricks included when `withBricks`.
  SceneSampler sampler(bool withBricks) const;
  SceneRay ray(int x, int y) const;
  // Pixel (x, y)'s rays into r.modality[0 .. count()), the others untouched: a caster's SceneRay
  // kept for a tile is not zeroed again for every pixel (288 bytes).
  void setRay(int x, int y, SceneRay& r) const;
  // When a prediction leaves at least this share of the rays due at the next frame, it did not
  // pay for itself: frames are cast without prediction for a while (as brute force casts them).
  static constexpr double kPlainShare = 0.95;
  // SL1: per modality the samples inside its sample box; false when every range is empty.
  bool sl1(const SceneRay& ray, SampleRange* out) const;

  const Camera& camera() const { return modalities.front().view.camera; }
  int count() const { return int(modalities.size()); }

  std::vector<CoherentModality> modalities;
  FusionMode fusion;
  int frames;

 private:
  int threads_ = 0;
  bool prepared_ = false;
};

}  // namespace tvcast
