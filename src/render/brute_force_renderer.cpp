#include "render/brute_force_renderer.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "core/parallel.h"
#include "core/seconds_since.h"
#include "render/caster.h"
#include "render/plain_ray_pairs.h"
#include "render/tile_order.h"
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
                                   settings.compositing == Compositing::Emission ? makeShader(m, camera) : nullptr, m});
}

void BruteForceRenderer::setCamera(const Camera& camera) {
  for (Modality& m : modalities_) {
    m.view = ViewRays(camera, glm::inverse(m.sequence.worldFromIndex()), settings_);
    m.shader = settings_.compositing == Compositing::Emission ? makeShader(m.data, camera) : nullptr;
  }
  forgetSl1Ranges();
  if (prepared_ && settings_.method == Method::BfSl2) prepareSl2();
}

void BruteForceRenderer::preprocess() {
  const bool sl2 = settings_.method == Method::BfSl2;
  // BF-SL1 without a region takes SL1's box from the TRL's encoder (the same box: ofTrl), which
  // saves a pass over every frame (fireball: about a fifth of BF-SL1's pre-processing).
  for (Modality& m : modalities_) {
    const Classifier* relevance = sl2 ? &m.classifier : nullptr;
    m.summary = !sl2 && !m.region && m.data.trl ? TemporalSummary::ofTrl(*m.data.trl)
                                                : TemporalSummary::scan(m.sequence, m.tf.emptyThreshold, relevance,
                                                                        settings_.threads);
  }
  if (sl2) prepareSl2();
  forgetSl1Ranges();
  prepared_ = true;
}

void BruteForceRenderer::forgetSl1Ranges() {
  sl1Ranges_ = {};
  sl1Scales_ = {};
  sl1Kept_ = false;
}

void BruteForceRenderer::prepareSl2() {
  const int n = int(modalities_.size());
  const Camera& cam = modalities_.front().view.camera;
  const std::size_t pixels = std::size_t(cam.width) * std::size_t(cam.height);
  const TileOrder order(cam.width, cam.height, settings_.tileSize);
  sl2Ranges_.assign(order.size * std::size_t(n), {});
  for (int i = 0; i < n; ++i) {
    const Modality& m = modalities_[std::size_t(i)];
    const CellGrid& cells = m.summary.relevantCells;
    const CellGrid* region = m.region.get();
    const std::vector<SampleRange> r =
        sl2Intervals(m.view, m.summary.nonEmptyBox, m.sequence.dims(), cells.cells, settings_,
                     [&cells, region](std::size_t c) { return cells.at(c) && (!region || region->at(c)); });
    for (std::size_t p = 0; p < pixels; ++p) {
      const std::size_t q = order.at(int(p % std::size_t(cam.width)), int(p / std::size_t(cam.width)));
      sl2Ranges_[q * std::size_t(n) + std::size_t(i)] = r[p];
    }
  }
}

void BruteForceRenderer::buildFrameBricks(int frame) const {
  frameBricks_.resize(modalities_.size());
  bricksFrame_.resize(modalities_.size(), -1);
  for (std::size_t i = 0; i < modalities_.size(); ++i) {
    const Modality& m = modalities_[i];
    const int f = m.sequence.isStatic() ? 0 : frame;
    if (!frameBricks_[i]) frameBricks_[i].emplace(m.sequence.dims(), m.region.get());
    if (bricksFrame_[i] == f) continue;  // a static modality's once
    frameBricks_[i]->build(VolumeView::of(readers_[i].volume()), m.classifier, settings_.threads);
    bricksFrame_[i] = f;
  }
}

void BruteForceRenderer::render(int first, int last, const FrameSink& sink) {
  for (int f = first; f <= last; ++f) {
    FrameStats stats;
    sink(f, renderFrame(f, stats), stats);
  }
}

ViewRays::PixelRect BruteForceRenderer::sl1Boxes(std::optional<Box>* boxes) const {
  ViewRays::PixelRect reach;
  for (std::size_t i = 0; i < modalities_.size(); ++i) {
    std::optional<Box>& box = boxes[i] = modalities_[i].summary.nonEmptyBox;
    if (leapFrameBricks_ && box) {
      const std::optional<Box>& active = frameBricks_[i]->activeBox();
      if (active && !box->intersect(*active).empty()) box = box->intersect(*active);
      else box.reset();
    }
    const ViewRays::PixelRect r = modalities_[i].view.footprint(box);
    if (r.x0 >= r.x1) continue;
    reach = reach.x0 >= reach.x1 ? r : ViewRays::PixelRect{std::min(reach.x0, r.x0), std::min(reach.y0, r.y0),
                                                           std::max(reach.x1, r.x1), std::max(reach.y1, r.y1)};
  }
  return reach;
}

void BruteForceRenderer::readFrame(int frame) const {
  if (readers_.empty())
    for (const Modality& m : modalities_) readers_.emplace_back(m.sequence);
  quads_.resize(modalities_.size());
  quadsFor_.resize(modalities_.size(), -1);
  for (std::size_t i = 0; i < modalities_.size(); ++i) {
    const int f = modalities_[i].sequence.isStatic() ? 0 : frame;
    const Volume& v = readers_[i].read(f);  // a frame held is not read again (a static one: once)
    if (quadsFor_[i] != f && VoxelQuads::suits(v, settings_.interpolation)) {
      quads_[i].build(v, settings_.threads);
      quadsFor_[i] = f;
    }
  }
  if (leapFrameBricks_) buildFrameBricks(frame);
}

SceneSampler BruteForceRenderer::frameScene() const {
  SceneSampler scene;
  scene.count = int(modalities_.size());
  scene.fusion = fusion_;
  for (std::size_t i = 0; i < modalities_.size(); ++i) {
    ModalitySampler& sm = scene.modality[i];
    sm.volume = VolumeView::of(readers_[i].volume());
    sm.classifier = &modalities_[i].classifier;
    sm.region = modalities_[i].region.get();
    sm.sampleRegion = modalities_[i].sampleRegion.get();
    sm.shader = modalities_[i].shader.get();
    if (quadsFor_[i] >= 0) sm.quads = quads_[i].words(), sm.brickMax = quads_[i].brickMaxima();
  }
  return scene;
}

void BruteForceRenderer::castTile(const FrameCast& c, int x0, int y0, int x1, int y1, FrameStats& ts) const {
  const int n = int(modalities_.size()), w = modalities_.front().view.camera.width;
  SceneRay ray;  // modalities 0 .. n - 1 set per pixel (made once: zeroing it per pixel showed in perf)
  SampleRange ranges[kMaxModalities];
  TrimGate gates[kMaxModalities];
  const auto took = [&](std::size_t p, const RayResult& res) {
    markCast(p);
    ++ts.raysCast;
    ts.samples += res.samples;
    c.image.pixels[p] = res.color;
  };
  const bool pairs = plainCasts(c.scene, settings_);
  PlainRayPairs<std::size_t, decltype(took)> plain(c.scene, settings_, took);
  const std::size_t tileStart = TileOrder(w, modalities_.front().view.camera.height, settings_.tileSize).tileStart(x0, y0);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
      // The kept ranges' and scales' record (tile order: a tile's records lie together).
      const std::size_t q = tileStart + std::size_t(y - y0) * std::size_t(settings_.tileSize) + std::size_t(x - x0);
      if (c.only && !(*c.only)[p]) {
        ++ts.raysUnchanged;
        c.image.pixels[p] = Rgba{};
        continue;
      }
      if (!c.reach.contains(x, y)) {
        ++ts.raysMissed;
        if (c.drawn.contains(x, y)) c.image.pixels[p] = Rgba{};
        continue;
      }
      // Kept ranges (BF-SL2's, or SL1's from the view's first whole frame) are known before the
      // ray: a pixel whose kept ranges are all empty sets up none.
      const LargeVector<SampleRange>* keptRanges = c.sl2 ? &sl2Ranges_ : c.reuse ? &sl1Ranges_ : nullptr;
      const SampleRange* kept = keptRanges ? keptRanges->data() + q * std::size_t(n) : nullptr;
      if (kept && std::all_of(kept, kept + n, [](const SampleRange& r) { return r.empty(); })) {
        ++ts.raysMissed;
        c.image.pixels[p] = Rgba{};
        continue;
      }
      // The step scale is the camera's (every view's), kept with SL1's ranges.
      const double scale = c.reuse ? sl1Scales_[q] : modalities_.front().view.stepScale(x, y);
      if (c.keep) sl1Scales_[q] = scale;
      bool empty = true;
      for (int i = 0; i < n; ++i) {
        const Modality& m = modalities_[std::size_t(i)];
        ray.modality[i] = m.view.ray(x, y, scale);
        if (kept) {
          ranges[i] = kept[i];
        } else {
          ranges[i] = m.view.sl1(ray.modality[i], c.boxes[i]);
          if (c.keep) sl1Ranges_[q * std::size_t(n) + std::size_t(i)] = ranges[i];
        }
        if (leapFrameBricks_ && !ranges[i].empty() && (gates[i].next() || trimEveryRay_)) {
          const SampleRange all = ranges[i];
          ranges[i] = frameBricks_[std::size_t(i)]->trim(ray.modality[i], all);
          gates[i].took(all, ranges[i]);
        }
        empty = empty && ranges[i].empty();
      }
      if (empty) {
        ++ts.raysMissed;
        c.image.pixels[p] = Rgba{};
        continue;
      }
      if (pairs) plain.add(p, ray.modality[0], ranges[0]);
      else took(p, castScene(c.scene, ray, ranges, settings_));
    }
  plain.finish();
}

const Image& BruteForceRenderer::renderFrame(int frame, FrameStats& stats, const std::vector<std::uint8_t>* only) const {
  if (!prepared_) throw std::logic_error("BruteForceRenderer::renderFrame before preprocess");
  const auto start = std::chrono::steady_clock::now();
  readFrame(frame);
  const double step = secondsSince(start);
  const int w = modalities_.front().view.camera.width, h = modalities_.front().view.camera.height;
  if (image_.width != w || image_.height != h) image_ = Image(w, h), drawn_ = {};
  beginCasts(std::size_t(w) * std::size_t(h));
  FrameCast c{frameScene(), image_, only};
  c.sl2 = settings_.method == Method::BfSl2;
  c.reach = sl1Boxes(c.boxes);
  c.drawn = drawn_;
  // SL1's ranges depend on the view and the temporal boxes only: computed in the view's first whole
  // frame, read in the next (perf showed the ray-box tests at about 4 % of BF-SL1's frames), with
  // the rays' step scales (a square root and a division per pixel: 3 %); a pixel whose kept ranges
  // are all empty sets up no ray.
  c.reuse = sl1Kept_ && !leapFrameBricks_;
  c.keep = !c.sl2 && !leapFrameBricks_ && !only && !sl1Kept_;
  if (c.keep) {
    const TileOrder order(w, h, settings_.tileSize);
    reserveOnHugePages(sl1Ranges_, order.size * modalities_.size());
    reserveOnHugePages(sl1Scales_, order.size);
    sl1Ranges_.resize(order.size * modalities_.size());
    sl1Scales_.resize(order.size);
  }
  TileStats tiles(w, h, settings_.tileSize);
  tiles.run(settings_.threads,
            [&](int x0, int y0, int x1, int y1, FrameStats& ts) { castTile(c, x0, y0, x1, y1, ts); });
  sl1Kept_ = sl1Kept_ || c.keep;
  drawn_ = c.reach;  // every pixel outside the reach is transparent now
  stats = tiles.sum();
  stats.frame = frame;
  stats.stepSeconds = step;
  stats.seconds = secondsSince(start);
  return image_;
}

}  // namespace tvcast
