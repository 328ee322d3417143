#include "render/brute_force_renderer.h"

#include <chrono>
#include <stdexcept>

#include "core/parallel.h"
#include "render/caster.h"
#include "render/tile_stats.h"

namespace tvcast {

BruteForceRenderer::BruteForceRenderer(const Scene& scene, const Camera& camera, const RenderSettings& settings)
    : settings_(settings), fusion_(scene.fusion), frames_(scene.frames()) {
  if (settings.method != Method::BfSl1 && settings.method != Method::BfSl2)
    throw std::invalid_argument("BruteForceRenderer renders bf-sl1 and bf-sl2 only");
  scene.check();
  for (const auto& m : scene.modalities)
    modalities_.push_back(Modality{m.decoded, m.tf, m.region, m.sampleRegion, Classifier::forVoxels(m.tf, classifierStep(settings, m.tf.opacityUnit_mm), m.decoded.type(), m.decoded.valueRange()),
                                   ViewRays(camera, glm::inverse(m.decoded.worldFromIndex()), settings), TemporalSummary(),
                                   settings.compositing == Compositing::Emission ? makeShader(m, camera) : nullptr});
}

void BruteForceRenderer::preprocess() {
  const bool sl2 = settings_.method == Method::BfSl2;
  const int n = int(modalities_.size());
  const Camera& cam = modalities_.front().view.camera;
  const std::size_t pixels = std::size_t(cam.width) * std::size_t(cam.height);
  if (sl2) sl2Ranges_.assign(pixels * std::size_t(n), {});
  for (int i = 0; i < n; ++i) {
    Modality& m = modalities_[std::size_t(i)];
    m.summary = TemporalSummary::scan(m.sequence, m.tf.emptyThreshold, sl2 ? &m.classifier : nullptr, settings_.threads);
    if (!sl2) continue;
    const CellGrid& cells = m.summary.relevantCells;
    const CellGrid* region = m.region.get();
    const std::vector<SampleRange> r =
        sl2Intervals(m.view, m.summary.nonEmptyBox, m.sequence.dims(), cells.cells, settings_,
                     [&cells, region](std::size_t c) { return cells.at(c) && (!region || region->at(c)); });
    for (std::size_t p = 0; p < pixels; ++p) sl2Ranges_[p * std::size_t(n) + std::size_t(i)] = r[p];
  }
  prepared_ = true;
}

void BruteForceRenderer::render(int first, int last, const FrameSink& sink) {
  for (int f = first; f <= last; ++f) {
    FrameStats stats;
    const Image image = renderFrame(f, stats);
    sink(f, image, stats);
  }
}

Image BruteForceRenderer::renderFrame(int frame, FrameStats& stats, const std::vector<std::uint8_t>* only) const {
  if (!prepared_) throw std::logic_error("BruteForceRenderer::renderFrame before preprocess");
  const auto start = std::chrono::steady_clock::now();
  const int n = int(modalities_.size());
  SceneSampler scene;
  scene.count = n;
  scene.fusion = fusion_;
  frameBuffers_.resize(modalities_.size());
  for (std::size_t i = 0; i < modalities_.size(); ++i) {
    const Sequence& seq = modalities_[i].sequence;
    const bool read = frameBuffers_[i].dims().count() > 0;
    if (!seq.isStatic() || !read) seq.frameInto(seq.isStatic() ? 0 : frame, frameBuffers_[i]);  // a static frame once
  }
  for (int i = 0; i < n; ++i) {
    scene.modality[i].volume = VolumeView::of(frameBuffers_[std::size_t(i)]);
    scene.modality[i].classifier = &modalities_[std::size_t(i)].classifier;
    scene.modality[i].region = modalities_[std::size_t(i)].region.get();
    scene.modality[i].sampleRegion = modalities_[std::size_t(i)].sampleRegion.get();
    scene.modality[i].shader = modalities_[std::size_t(i)].shader.get();
  }
  const int w = modalities_.front().view.camera.width, h = modalities_.front().view.camera.height;
  const int tile = settings_.tileSize;
  Image image(w, h);
  beginCasts(std::size_t(w) * std::size_t(h));
  const bool sl2 = settings_.method == Method::BfSl2;
  TileStats tiles(w, h, tile);
  tiles.run(settings_.threads, [&](int x0, int y0, int x1, int y1, FrameStats& ts) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
        if (only && !(*only)[p]) {
          ++ts.raysUnchanged;
          continue;
        }
        SceneRay ray;
        SampleRange ranges[kMaxModalities];
        bool empty = true;
        for (int i = 0; i < n; ++i) {
          const Modality& m = modalities_[std::size_t(i)];
          ray.modality[i] = m.view.ray(x, y);
          ranges[i] = sl2 ? sl2Ranges_[p * std::size_t(n) + std::size_t(i)] : m.view.sl1(ray.modality[i], m.summary.nonEmptyBox);
          empty = empty && ranges[i].empty();
        }
        if (empty) {
          ++ts.raysMissed;
          continue;
        }
        const RayResult res = castScene(scene, ray, ranges, settings_);
        markCast(p);
        ++ts.raysCast;
        ts.samples += res.samples;
        image.at(x, y) = res.color;
      }
  });
  stats = tiles.sum();
  stats.frame = frame;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return image;
}

}  // namespace tvcast
