#include "ooc/ooc_renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cstring>
#include <functional>
#include <limits>
#include <stdexcept>

#include "core/memory.h"
#include "core/parallel.h"
#include "core/study_frames.h"
#include "render/brick_grid.h"
#include "render/scene_sampler.h"

namespace tvcast {

namespace {

// Pixel rectangle covering the projection of a world-space box, one pixel of margin; the whole
// image when part of the box is behind a perspective eye.
void footprint(const Camera& cam, const Camera::Basis& b, const glm::dvec3& lo, const glm::dvec3& hi, int& x0, int& y0,
               int& x1, int& y1) {
  double minX = 1e300, minY = 1e300, maxX = -1e300, maxY = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 v = Box{lo, hi}.corner(c) - cam.eye;
    double sx, sy;
    if (cam.projection == Projection::Perspective) {
      const double z = glm::dot(v, b.forward);
      if (z <= 1e-6) {
        x0 = 0, y0 = 0, x1 = cam.width, y1 = cam.height;
        return;
      }
      sx = glm::dot(v, b.right) / (z * b.halfWidth);
      sy = glm::dot(v, b.up) / (z * b.halfHeight);
    } else {
      sx = glm::dot(v, b.right) / b.halfWidth;
      sy = glm::dot(v, b.up) / b.halfHeight;
    }
    // The tile's pixels (the whole image's, less the tile's offset).
    const double px = (sx + 1.0) * cam.imageWidth() / 2.0 - 0.5 - cam.tileX,
                 py = (1.0 - sy) * cam.imageHeight() / 2.0 - 0.5 - cam.tileY;
    minX = std::min(minX, px), maxX = std::max(maxX, px);
    minY = std::min(minY, py), maxY = std::max(maxY, py);
  }
  auto clampTo = [](double v, int n) { return int(std::clamp(v, -1.0, double(n) + 1.0)); };
  x0 = std::max(0, clampTo(std::floor(minX) - 1, cam.width));
  y0 = std::max(0, clampTo(std::floor(minY) - 1, cam.height));
  x1 = std::min(cam.width, clampTo(std::ceil(maxX) + 2, cam.width));
  y1 = std::min(cam.height, clampTo(std::ceil(maxY) + 2, cam.height));
}

}  // namespace

OutOfCoreRenderer::OutOfCoreRenderer(std::shared_ptr<const BlockStore> store, const std::vector<TransferFunction>& tfs,
                                     FusionMode fusion, const Camera& camera, const RenderSettings& settings,
                                     std::size_t memoryBudget, bool countProcess,
                                     const std::vector<std::shared_ptr<const GradientVolume>>& gradients,
                                     const std::vector<std::shared_ptr<const SampleRegion>>& regions)
    : store_(store), fusion_(fusion), settings_(settings), camera_(camera), cache_(store, SIZE_MAX, settings.threads) {
  if (!supports(settings.method))
    throw std::invalid_argument(std::string("out-of-core rendering supports bf-sl1, coh-sl1, coh-sl3 and simul; ") +
                                "SL2 needs a pass over the whole grid per view");
  const auto& mods = store_->modalities();
  if (mods.empty() || mods.size() > std::size_t(kMaxModalities) || tfs.size() != mods.size())
    throw std::invalid_argument("out-of-core rendering: one transfer function per stored modality, 1 to 4 modalities");
  std::size_t shadingBytes = 0;  // the shaded modalities' normals and lighting tables
  for (std::size_t m = 0; m < mods.size(); ++m) {
    shadingBytes += setUpShading(m, tfs[m], m < gradients.size() ? gradients[m] : nullptr);
    regions_[m] = m < regions.size() ? regions[m] : nullptr;
    if (mods[m].region != (regions_[m] != nullptr))
      throw std::invalid_argument("out-of-core rendering: modality '" + mods[m].name + "' is " +
                                  (mods[m].region ? "clipped in the store but no region was given"
                                                  : "not clipped in the store but a region was given"));
    classifiers_.push_back(Classifier::forVoxels(tfs[m], classifierStep(settings, tfs[m].opacityUnit_mm),
                                                 mods[m].layout.type, mods[m].valueRange));
    // The frame files' cell activity is exact for this transfer function (FrameBlock).
    fromSlices_[m] = mods[m].hasSlices() && tfs[m].emptyThreshold == mods[m].activityThreshold &&
                     tfs[m].selection == mods[m].activitySelection;
    views_.emplace_back(camera, glm::inverse(mods[m].layout.worldFromIndex), settings);
  }
  std::vector<int> counts;
  for (const auto& m : mods) counts.push_back(m.frames);
  const StudyFrames f = StudyFrames::of(counts);
  if (f.misfit >= 0)
    throw std::invalid_argument("out-of-core rendering: " + f.why(mods[std::size_t(f.misfit)].name, mods[std::size_t(f.misfit)].frames));
  frames_ = f.frames;
  // Study spans: those of the first time-varying modality (all share the span length).
  const StoredModality* tv = nullptr;
  for (const auto& m : mods)
    if (m.frames > 1) {
      tv = &m;
      break;
    }
  if (tv)
    for (const auto& s : tv->spans) spans_.push_back(Span{s.first, s.frames});
  else
    spans_.push_back(Span{0, 1});
  for (Span& s : spans_)
    for (std::size_t m = 0; m < mods.size(); ++m) {
      s.modalitySpan[m] = mods[m].frames == 1 ? 0 : mods[m].spanOf(s.first);
      const SpanInfo& si = mods[m].spans[std::size_t(s.modalitySpan[m])];
      if (mods[m].frames > 1 && (si.first != s.first || si.frames != s.frames))
        throw std::invalid_argument("out-of-core rendering: the modalities' time spans differ");
    }
  const std::size_t pixels = std::size_t(camera.width) * std::size_t(camera.height);
  const std::size_t n = mods.size();
  // Image, T-Buffer (next frame, ranges, walk state), the rays' step scales and, for Simul, a colour
  // per pixel and frame.
  fixedBytes_ = pixels * (sizeof(Rgba) * 2 + sizeof(int) * 3 + 2 + n * (sizeof(SampleRange) + 2 * sizeof(int)) +
                          sizeof(double)) +
                shadingBytes;
  if (settings.method == Method::Simul) {
    int longest = 1;
    for (const Span& s : spans_) longest = std::max(longest, s.frames);
    fixedBytes_ += pixels * (std::size_t(longest) * (sizeof(Rgba) + 2) + 2 * sizeof(Rgba) + 3 * sizeof(int));
  }
  if (memoryBudget > 0) {
    auto kib = [](std::size_t b) { return std::to_string((b + 1023) / 1024) + " KiB"; };
    if (countProcess) processBytes_ = residentSetBytes();
    if (memoryBudget <= fixedBytes_ + processBytes_)
      throw std::invalid_argument("memory budget of " + kib(memoryBudget) + " cannot hold a " +
                                  std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                                  " image and its per-pixel state (" + kib(fixedBytes_) + ")" +
                                  (countProcess ? " besides what the process holds (" + kib(processBytes_) + ")" : "") +
                                  " with room for blocks");
    cache_ = BlockCache(store_, memoryBudget - fixedBytes_ - processBytes_, settings.threads);
  }
  // A ray is set up once per unit it meets: its square root and division are kept per pixel (the
  // camera's, so one value serves every modality's view).
  stepScales_.resize(pixels);
  forEachIndex(camera.height, settings.threads, [&](int y) {
    for (int x = 0; x < camera.width; ++x)
      stepScales_[std::size_t(y) * std::size_t(camera.width) + std::size_t(x)] = views_.front().stepScale(x, y);
  });
}

std::size_t OutOfCoreRenderer::setUpShading(std::size_t m, const TransferFunction& tf,
                                            const std::shared_ptr<const GradientVolume>& gradients) {
  const StoredModality& sm = store_->modalities()[m];
  if (!tf.usesGradient() || settings_.compositing != Compositing::Emission) return 0;
  if (sm.frames > 1) {  // lit from its blocks' voxels, which need the halo the gradients read
    if (sm.halo < 1)
      throw std::invalid_argument("out-of-core rendering: the block store of modality '" + sm.name +
                                  "' was built without shading, so its blocks lack the voxels the gradients read "
                                  "(rebuild the store with the shaded transfer function)");
    shaders_[m] = std::make_unique<SampleShader>(tf, sm.layout.worldFromIndex, nullptr, camera_.basis().forward);
    return std::size_t(1) << 12;
  }
  if (!gradients || !(gradients->dims == sm.layout.dims))
    throw std::invalid_argument("out-of-core rendering: no normals for the shaded modality '" + sm.name + "'");
  shaders_[m] = std::make_unique<SampleShader>(tf, sm.layout.worldFromIndex, gradients, camera_.basis().forward);
  return (gradients->normal.size() + gradients->magnitude.size()) * 2 + (std::size_t(1) << 19);
}

std::vector<std::uint8_t> OutOfCoreRenderer::prepareUnits(const Span& sp, int lt,
                                                         const std::function<bool(const Unit&)>& wanted) {
  const auto& mods = store_->modalities();
  const int n = int(mods.size());
  const auto blocksOf = [&](int m) -> const std::vector<BlockInfo>& {
    return mods[std::size_t(m)].spans[std::size_t(sp.modalitySpan[m])].blocks;
  };
  std::vector<BlockCache::FrameRef> refs;
  std::vector<std::vector<std::uint8_t>> listed(static_cast<std::size_t>(n));  // per modality and block
  for (int m = 0; m < n; ++m)
    if (fromSlices_[m]) listed[std::size_t(m)].assign(blocksOf(m).size(), 0);
  std::vector<std::uint8_t> units(sp.units.size(), 0);
  for (std::size_t i = 0; i < sp.units.size(); ++i) {
    const Unit& u = sp.units[i];
    if (!wanted(u)) continue;
    units[i] = 1;
    for (int m = 0; m < n; ++m) {
      if (!fromSlices_[m] || u.leaf[m] < 0 || listed[std::size_t(m)][std::size_t(u.leaf[m])]) continue;
      listed[std::size_t(m)][std::size_t(u.leaf[m])] = 1;
      if (blocksOf(m)[std::size_t(u.leaf[m])].nonEmpty) refs.push_back({m, sp.modalitySpan[m], u.leaf[m]});
    }
  }
  cache_.prepareFrames(refs, lt);
  return units;
}

int OutOfCoreRenderer::spanOf(int frame) const {
  for (std::size_t s = 0; s < spans_.size(); ++s)
    if (frame >= spans_[s].first && frame < spans_[s].first + spans_[s].frames) return int(s);
  throw std::out_of_range("frame " + std::to_string(frame) + " is outside the study's " + std::to_string(frames_));
}

void OutOfCoreRenderer::preprocess() {
  const auto& mods = store_->modalities();
  const int n = int(mods.size());
  const Camera::Basis basis = camera_.basis();
  const bool perspective = camera_.projection == Projection::Perspective;
  for (Span& span : spans_) {
    // Per modality: leaves front to back, with their footprints and world boxes.
    struct Leaf {
      int block;
      int x0, y0, x1, y1;
      glm::dvec3 wlo, whi;
    };
    std::vector<std::vector<Leaf>> order(static_cast<std::size_t>(n));
    for (int m = 0; m < n; ++m) {
      const StoredModality& sm = mods[std::size_t(m)];
      const SpanInfo& si = sm.spans[std::size_t(span.modalitySpan[m])];
      // SL1: the temporal bounding box over the whole sequence, as in core.
      const Box grid = gridBox(sm.layout.dims);
      std::optional<Box> all;
      for (const SpanInfo& other : sm.spans)
        if (other.nonEmpty) all = all ? Box{glm::min(all->lo, other.nonEmpty->lo), glm::max(all->hi, other.nonEmpty->hi)} : other.nonEmpty;
      span.sampleBox[m].reset();
      if (all) span.sampleBox[m] = sampleBoxAround(*all, grid.lo, grid.hi);
      std::vector<OctreeLeaf> leaves;
      for (const auto& b : si.blocks) leaves.push_back({b.path, b.lo, b.hi});
      const IndexRay r = views_[std::size_t(m)].unjitteredRay(0, 0);
      const Dims cd = CellGrid::cellDims(sm.layout.dims);
      for (std::size_t i : frontToBack(leaves, {cd.x, cd.y, cd.z}, sm.grain, perspective, r.of, r.df)) {
        const BlockInfo& b = si.blocks[i];
        Leaf leaf{int(i), 0, 0, 0, 0, {}, {}};
        // The samples whose cells are in the block lie in its cell box, within a voxel.
        const Box world = Box{glm::dvec3(b.lo) - 1.0, glm::dvec3(b.hi) + 1.0}.transformed(sm.layout.worldFromIndex);
        leaf.wlo = world.lo;
        leaf.whi = world.hi;
        footprint(camera_, basis, leaf.wlo, leaf.whi, leaf.x0, leaf.y0, leaf.x1, leaf.y1);
        if (leaf.x0 < leaf.x1 && leaf.y0 < leaf.y1) order[std::size_t(m)].push_back(leaf);
      }
    }
    // Units in the nested order: per modality before, its blocks front to back, after.
    span.units.clear();
    Unit u;
    std::function<void(int, bool, int, int, int, int, glm::dvec3, glm::dvec3)> nest =
        [&](int m, bool anyBlock, int x0, int y0, int x1, int y1, glm::dvec3 lo, glm::dvec3 hi) {
          if (m == n) {
            if (anyBlock) {
              u.x0 = x0, u.y0 = y0, u.x1 = x1, u.y1 = y1;
              span.units.push_back(u);
            }
            return;
          }
          u.leaf[m] = kBefore;
          nest(m + 1, anyBlock, x0, y0, x1, y1, lo, hi);
          for (const Leaf& l : order[std::size_t(m)]) {
            const int a0 = std::max(x0, l.x0), b0 = std::max(y0, l.y0), a1 = std::min(x1, l.x1), b1 = std::min(y1, l.y1);
            const glm::dvec3 nlo = glm::max(lo, l.wlo), nhi = glm::min(hi, l.whi);
            if (a0 >= a1 || b0 >= b1 || nlo.x > nhi.x || nlo.y > nhi.y || nlo.z > nhi.z) continue;
            u.leaf[m] = l.block;
            nest(m + 1, true, a0, b0, a1, b1, nlo, nhi);
          }
          u.leaf[m] = kAfter;
          nest(m + 1, anyBlock, x0, y0, x1, y1, lo, hi);
        };
    nest(0, false, 0, 0, camera_.width, camera_.height, glm::dvec3(-1e300), glm::dvec3(1e300));
  }
  prepared_ = true;
}

void OutOfCoreRenderer::render(int first, int last, const FrameSink& sink) {
  if (!prepared_) throw std::logic_error("OutOfCoreRenderer::render before preprocess");
  if (first < 0 || last >= frames_ || first > last) throw std::out_of_range("OutOfCoreRenderer::render: bad frames");
  if (settings_.method == Method::Simul) renderSimul(first, last, sink);
  else renderFrames(first, last, sink);
}

void OutOfCoreRenderer::setRay(int x, int y, SceneRay& r) const {
  const double scale = stepScales_[std::size_t(y) * std::size_t(camera_.width) + std::size_t(x)];
  for (std::size_t m = 0; m < views_.size(); ++m) r.modality[m] = views_[m].ray(x, y, scale);
}

void OutOfCoreRenderer::sl1Ranges(const Span& sp, LargeVector<SampleRange>& ranges,
                                  const std::function<void(std::size_t, const SampleRange*)>& fn) {
  const int w = camera_.width, n = int(views_.size());
  forEachTile(w, camera_.height, settings_.tileSize, settings_.threads, [&](int x0, int y0, int x1, int y1) {
    SceneRay r;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
        setRay(x, y, r);
        SampleRange* rp = ranges.data() + p * std::size_t(n);
        for (int m = 0; m < n; ++m) rp[m] = views_[std::size_t(m)].sl1(r.modality[m], sp.sampleBox[m]);
        fn(p, rp);
      }
  });
}

}  // namespace tvcast
