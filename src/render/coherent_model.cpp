#include "render/coherent_model.h"

#include <algorithm>


namespace tvcast {

CoherentModality::CoherentModality(const ModalityData& data, const Camera& camera, const RenderSettings& settings)
    : trl(data.trl),
      region(data.region),
      sampleRegion(data.sampleRegion),
      classifier(Classifier::forVoxels(data.tf, classifierStep(settings, data.tf.opacityUnit_mm), data.decoded.type(), data.decoded.valueRange())),
      view(camera, glm::inverse(data.trl->layout().worldFromIndex), settings),
      tf(data.tf),
      activity(std::make_shared<CellActivity>()),
      bricks(std::make_shared<BrickGrid>()),
      shader(settings.compositing == Compositing::Emission ? makeShader(data, camera) : nullptr) {}

CoherentModel::CoherentModel(const Scene& scene, const Camera& camera, const RenderSettings& settings)
    : fusion(scene.fusion), frames(scene.frames()), threads_(settings.threads) {
  scene.check();
  for (const auto& m : scene.modalities) modalities.emplace_back(m, camera, settings);
}

void CoherentModel::prepare(bool withBricks, ActivityCache* cache) {
  for (std::size_t i = 0; i < modalities.size(); ++i) {
    CoherentModality& m = modalities[i];
    const Box grid = gridBox(m.trl->dims());
    m.sampleBox.reset();
    if (m.trl->nonEmptyVoxels()) m.sampleBox = sampleBoxAround(*m.trl->nonEmptyVoxels(), grid.lo, grid.hi);
    if (frames == 1) continue;  // one frame: cast once, nothing to predict (no cell activity)
    // A shaded time-varying modality's samples read the 4^3 voxels around their cell.
    const int stencil = m.shader && m.trl->frames() > 1 ? 1 : 0;
    ActivityCache::Entry own;
    ActivityCache::Entry& e = cache ? cache->at(int(i), m.tf, stencil) : own;
    if (!e.activity)
      e.activity = std::make_shared<CellActivity>(
          CellActivity::build(*m.trl, m.classifier, m.region.get(), frames, threads_, stencil));
    if (withBricks && !e.bricks) e.bricks = std::make_shared<BrickGrid>(BrickGrid::build(*e.activity, threads_));
    m.activity = e.activity;
    if (withBricks) m.bricks = e.bricks;
  }
  prepared_ = true;
}

void CoherentModel::seek(int t) {
  for (auto& m : modalities) {
    if (m.trl->frames() > 1) m.trl->seek(t);
    if (frames > 1) m.activity->seek(t, true);  // lazily: the rays visit few of the cells that change
  }
}

SceneSampler CoherentModel::sampler(bool withBricks) const {
  SceneSampler s;
  s.count = count();
  s.fusion = fusion;
  for (int i = 0; i < s.count; ++i) {
    const CoherentModality& m = modalities[std::size_t(i)];
    ModalitySampler& o = s.modality[i];
    o.volume = VolumeView{m.trl->currentData(), m.trl->type(), m.trl->dims()};
    o.classifier = &m.classifier;
    o.activity = m.activity.get();
    o.bricks = withBricks ? m.bricks.get() : nullptr;
    o.region = m.region.get();
    o.sampleRegion = m.sampleRegion.get();
    o.shader = m.shader.get();
  }
  return s;
}

SceneRay CoherentModel::ray(int x, int y) const {
  SceneRay r;
  setRay(x, y, r);
  return r;
}

void CoherentModel::setRay(int x, int y, SceneRay& r) const {
  const double scale = modalities.front().view.stepScale(x, y);  // the camera's: every view's
  for (std::size_t i = 0; i < modalities.size(); ++i) r.modality[i] = modalities[i].view.ray(x, y, scale);
}

bool CoherentModel::sl1(const SceneRay& ray, SampleRange* out) const {
  bool any = false;
  for (std::size_t i = 0; i < modalities.size(); ++i) {
    out[i] = modalities[i].view.sl1(ray.modality[i], modalities[i].sampleBox);
    any = any || !out[i].empty();
  }
  return any;
}

}  // namespace tvcast
