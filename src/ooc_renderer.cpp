#include "ooc_renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cstring>
#include <functional>
#include <limits>
#include <stdexcept>

#include "brick_grid.h"
#include "brute_force_renderer.h"
#include "memory_tuning.h"
#include "compositing.h"
#include "parallel.h"

namespace tvcast {

namespace {

Classifier classifierFor(const StoredModality& m, const TransferFunction& tf, double step) {
  if (m.layout.type == VoxelType::UInt8) return Classifier(tf, step, {0.0, 255.0}, 256);
  return Classifier(tf, step, m.valueRange, 4096);
}

// One modality of a unit as the walk samples it.
struct UnitModality {
  int status = OutOfCoreRenderer::kBefore;  // a block, or kBefore / kAfter
  const void* data = nullptr;
  VoxelType type = VoxelType::UInt8;
  Dims voxels, cells;   // the block's
  glm::ivec3 lo{0}, hi{0};  // the block's cells, full grid
  Dims grid;            // the full grid's voxels
  const CellActivity* activity = nullptr;
  const CellGrid* region = nullptr;
  const Classifier* classifier = nullptr;
  bool empty = false;   // no voxel of the block is non-empty in the span: its samples are zero
  bool dead = false;    // no cell of the block is active from the walk's frame on (with activity)
  // At a span's first frame: bit per cell changing relevantly from the previous span's last frame
  // (nullptr: none), and whether any cell of the block does.
  const std::uint64_t* changed = nullptr;
  bool changedAny = false;
  double boxLo[3], boxHi[3];  // index-space region of the block's cells (open at the grid's faces)
};

// Whether no cell is active at some frame >= the activity's cursor (a TRL block's; a frame block
// keeps this with its slice).
bool noCellLive(const CellActivity& a) {
  for (const std::uint64_t w : a.liveBits)
    if (w) return false;
  return true;
}

struct WalkState {
  Rgba acc;
  int k = 0;            // next sample to take
  bool done = false;    // opaque, or past its last sample
  int next = 0;         // span frame of the first relevant change of the samples composited
  int samples = 0;
  int stop = INT_MAX;   // the sample of early termination
  int firstActive[kMaxModalities], lastActive[kMaxModalities];
  bool changed = false;  // probe: a sample's cell changed at the span's first frame
};

// Where the ray's next sample stands in a unit, from sample k on: moved to the next sample that
// some modality's range holds (kDone when there is none), then kOutside when it lies outside the
// unit, else kIn with the cell positions of the modalities present (`present`) in their blocks.
enum class SampleAt { kIn, kDone, kOutside };
SampleAt locateSample(const UnitModality* u, int n, const SceneRay& ray, const SampleRange* ranges, int& k,
                      ModalityMask& present, CellPosition* cp) {
  for (;;) {
    present = 0;
    int nextStart = INT_MAX;
    for (int m = 0; m < n; ++m) {
      const SampleRange& r = ranges[m];
      if (r.empty()) continue;
      if (k < r.k0) nextStart = std::min(nextStart, r.k0);
      else if (k <= r.k1) present |= ModalityMask(1u << m);
    }
    if (present) break;
    if (nextStart == INT_MAX) return SampleAt::kDone;
    k = nextStart;
  }
  for (int m = 0; m < n; ++m) {
    const UnitModality& um = u[m];
    if (!((present >> m) & 1u)) {
      const bool before = ranges[m].empty() || k < ranges[m].k0;
      if (um.status != (before ? OutOfCoreRenderer::kBefore : OutOfCoreRenderer::kAfter)) return SampleAt::kOutside;
      continue;
    }
    if (um.status < 0) return SampleAt::kOutside;
    CellPosition c = locate(um.grid, ray.modality[m].position(k));
    if (c.i < um.lo.x || c.i >= um.hi.x || c.j < um.lo.y || c.j >= um.hi.y || c.k < um.lo.z || c.k >= um.hi.z)
      return SampleAt::kOutside;
    c.i -= um.lo.x;
    c.j -= um.lo.y;
    c.k -= um.lo.z;
    cp[m] = c;
  }
  return SampleAt::kIn;
}

// From sample k, whose present modalities' samples are all zero while each stays in its block:
// the next sample where one of them may leave its block or a modality's range starts or ends.
int leapTarget(const UnitModality* u, int n, const SceneRay& ray, const SampleRange* ranges, ModalityMask present, int k) {
  int to = INT_MAX;
  for (int m = 0; m < n; ++m) {
    const SampleRange& r = ranges[m];
    if ((present >> m) & 1u) to = std::min(to, leapOutOf(ray.modality[m], u[m].boxLo, u[m].boxHi, k));
    if (r.empty()) continue;
    if (r.k0 > k) to = std::min(to, r.k0);
    if (r.k1 >= k) to = std::min(to, r.k1 + 1);
  }
  return to;
}

// Continues a ray over its samples in the unit, from st.k, onto st.acc. Stops at the first sample
// outside the unit (st.k is then that sample), at early termination or past the ray's last sample
// (st.done). With Predict (the TRL methods at span frame t), samples of cells inactive from t on
// are exactly zero and are not taken, and st.next takes the minimum of the samples' next relevant
// changes; otherwise (brute force) every sample inside its modality's region is taken.
template <bool Predict>
void walk(const UnitModality* u, int n, FusionMode fusion, const SceneRay& ray, const SampleRange* ranges,
          const RenderSettings& settings, int t, WalkState& st) {
  const float maxA = settings.maxOpacity;
  const Interpolation interp = settings.interpolation;
  for (;;) {
    ModalityMask present;
    CellPosition cp[kMaxModalities];
    const SampleAt at = locateSample(u, n, ray, ranges, st.k, present, cp);
    if (at == SampleAt::kDone) st.done = true;
    if (at != SampleAt::kIn) return;
    const int k = st.k;
    // Every present modality's block is empty, or inactive from t on: every sample until one of
    // them may leave its block (or a modality's range starts or ends) is zero. Leap there.
    bool leap = true;
    for (int m = 0; m < n && leap; ++m)
      if ((present >> m) & 1u) leap = u[m].empty || (Predict && u[m].dead);
    if (leap) {
      st.k = leapTarget(u, n, ray, ranges, present, k);
      continue;
    }
    Rgba s[kMaxModalities];
    ModalityMask active = 0;
    for (int m = 0; m < n; ++m) {
      if (!((present >> m) & 1u)) continue;
      const UnitModality& um = u[m];
      if (um.empty) continue;
      if constexpr (Predict) {
        const std::size_t cell = cellIndex(um.cells, cp[m]);
        if (!um.activity->live(cell)) continue;  // zero from t on
        const CellActivity::State cs = um.activity->state[cell];
        st.next = std::min(st.next, int(cs.next));
        if (CellActivity::activeFrom(cs, t + 1)) {
          if (st.firstActive[m] == INT_MAX) st.firstActive[m] = k;
          st.lastActive[m] = k;
        }
      } else {
        if (um.region && !um.region->at(cellIndex(um.region->cells, cp[m]))) continue;
      }
      s[m] = um.classifier->classify(sampleView(VolumeView{um.data, um.type, um.voxels}, cp[m], interp));
      active |= ModalityMask(1u << m);
      ++st.samples;
    }
    st.k = k + 1;
    if (!active) continue;
    const Rgba f = n == 1 ? s[0] : fuseSamples(fusion, s, active);
    if (compositeSample(st.acc, f, maxA)) {
      st.done = true;
      st.stop = k;
      return;
    }
  }
}

// At a span's first frame (span frame 0), goes over a ray's samples in the unit from st.k through
// st.stop (its last composited sample at the previous span's last frame, INT_MAX: all) without
// sampling them. Stops with st.changed when a sample's cell changes relevantly at the span's start
// (the ray is then recast); otherwise takes st.next and the SL3 bounds as a cast at frame 0 would.
// The samples the previous cast composited up to st.stop are then unchanged, and so is the colour.
void probe(const UnitModality* u, int n, const SceneRay& ray, const SampleRange* ranges, WalkState& st) {
  for (;;) {
    ModalityMask present;
    CellPosition cp[kMaxModalities];
    const SampleAt at = locateSample(u, n, ray, ranges, st.k, present, cp);
    if (at == SampleAt::kDone || st.k > st.stop) {
      st.done = true;
      return;
    }
    if (at == SampleAt::kOutside) return;
    const int k = st.k;
    bool leap = true;
    for (int m = 0; m < n; ++m) {
      if (!((present >> m) & 1u)) continue;
      const UnitModality& um = u[m];
      if (um.empty && um.changedAny) {  // an empty block with a change: conservatively changed
        st.changed = st.done = true;
        return;
      }
      leap = leap && !um.changedAny && (um.empty || um.dead);
    }
    if (leap) {
      st.k = leapTarget(u, n, ray, ranges, present, k);
      continue;
    }
    for (int m = 0; m < n; ++m) {
      if (!((present >> m) & 1u)) continue;
      const UnitModality& um = u[m];
      if (um.empty) continue;
      const std::size_t cell = cellIndex(um.cells, cp[m]);
      if (um.changed && ((um.changed[cell >> 6] >> (cell & 63)) & 1u)) {
        st.changed = st.done = true;
        return;
      }
      if (!um.activity->live(cell)) continue;
      const CellActivity::State cs = um.activity->state[cell];
      st.next = std::min(st.next, int(cs.next));
      if (CellActivity::activeFrom(cs, 1)) {
        if (st.firstActive[m] == INT_MAX) st.firstActive[m] = k;
        st.lastActive[m] = k;
      }
    }
    st.k = k + 1;
  }
}

// The sample a ray starts at: the first of any modality's range.
int startOf(const SampleRange* r, int n) {
  int k = INT_MAX;
  for (int m = 0; m < n; ++m)
    if (!r[m].empty()) k = std::min(k, r[m].k0);
  return k;
}

bool noSamples(const SampleRange* r, int n) { return startOf(r, n) == INT_MAX; }

// Pixel rectangle covering the projection of a world-space box, one pixel of margin; the whole
// image when part of the box is behind a perspective eye.
void footprint(const Camera& cam, const Camera::Basis& b, const glm::dvec3& lo, const glm::dvec3& hi, int& x0, int& y0,
               int& x1, int& y1) {
  double minX = 1e300, minY = 1e300, maxX = -1e300, maxY = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p{(c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z};
    const glm::dvec3 v = p - cam.eye;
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
    const double px = (sx + 1.0) * cam.width / 2.0 - 0.5, py = (1.0 - sy) * cam.height / 2.0 - 0.5;
    minX = std::min(minX, px), maxX = std::max(maxX, px);
    minY = std::min(minY, py), maxY = std::max(maxY, py);
  }
  auto clampTo = [](double v, int n) { return int(std::clamp(v, -1.0, double(n) + 1.0)); };
  x0 = std::max(0, clampTo(std::floor(minX) - 1, cam.width));
  y0 = std::max(0, clampTo(std::floor(minY) - 1, cam.height));
  x1 = std::min(cam.width, clampTo(std::ceil(maxX) + 2, cam.width));
  y1 = std::min(cam.height, clampTo(std::ceil(maxY) + 2, cam.height));
}

// World-space bounding box of index-space box [lo, hi].
void worldBox(const glm::dmat4& worldFromIndex, const glm::dvec3& lo, const glm::dvec3& hi, glm::dvec3& wlo,
              glm::dvec3& whi) {
  wlo = glm::dvec3(1e300), whi = glm::dvec3(-1e300);
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p{(c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z};
    const glm::dvec3 w = glm::dvec3(worldFromIndex * glm::dvec4(p, 1.0));
    wlo = glm::min(wlo, w), whi = glm::max(whi, w);
  }
}

// Runs fn(x0, y0, x1, y1) over the tiles of a pixel rectangle.
void forEachTileIn(int x0, int y0, int x1, int y1, int tile, int threads, const std::function<void(int, int, int, int)>& fn) {
  if (x1 <= x0 || y1 <= y0) return;
  // Small footprints run on this thread: starting workers would cost more than they save.
  if (std::int64_t(x1 - x0) * (y1 - y0) < 1024) threads = 1;
  forEachTile(x1 - x0, y1 - y0, tile, threads,
              [&](int a0, int b0, int a1, int b1) { fn(x0 + a0, y0 + b0, x0 + a1, y0 + b1); });
}

}  // namespace

OutOfCoreRenderer::OutOfCoreRenderer(std::shared_ptr<const BlockStore> store, const std::vector<TransferFunction>& tfs,
                                     FusionMode fusion, const Camera& camera, const RenderSettings& settings,
                                     std::size_t memoryBudget, bool countProcess)
    : store_(store), fusion_(fusion), settings_(settings), camera_(camera), cache_(store, SIZE_MAX, settings.threads) {
  if (!supports(settings.method))
    throw std::invalid_argument(std::string("out-of-core rendering supports bf-sl1, coh-sl1, coh-sl3 and simul; ") +
                                "SL2 needs a pass over the whole grid per view");
  const auto& mods = store_->modalities();
  if (mods.empty() || mods.size() > std::size_t(kMaxModalities) || tfs.size() != mods.size())
    throw std::invalid_argument("out-of-core rendering: one transfer function per stored modality, 1 to 4 modalities");
  for (std::size_t m = 0; m < mods.size(); ++m) {
    classifiers_.push_back(classifierFor(mods[m], tfs[m], settings.step_mm));
    // The frame files' cell activity is exact for this transfer function (FrameBlock).
    fromSlices_[m] = mods[m].hasSlices() && tfs[m].emptyThreshold == mods[m].activityThreshold &&
                     tfs[m].selection == mods[m].activitySelection;
    views_.emplace_back(camera, glm::inverse(mods[m].layout.worldFromIndex), settings.step_mm);
    frames_ = std::max(frames_, mods[m].frames);
  }
  for (const auto& m : mods)
    if (m.frames != 1 && m.frames != frames_)
      throw std::invalid_argument("out-of-core rendering: the time-varying modalities must have the same frames");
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
  // Image, T-Buffer (next frame, ranges, walk state) and, for Simul, a colour per pixel and frame.
  fixedBytes_ = pixels * (sizeof(Rgba) * 2 + sizeof(int) * 3 + 2 + n * (sizeof(SampleRange) + 2 * sizeof(int)));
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
      const IndexRay r = views_[std::size_t(m)].ray(0, 0);
      const Dims cd = CellGrid::cellDims(sm.layout.dims);
      for (std::size_t i : frontToBack(leaves, {cd.x, cd.y, cd.z}, sm.grain, perspective, r.of, r.df)) {
        const BlockInfo& b = si.blocks[i];
        Leaf leaf{int(i), 0, 0, 0, 0, {}, {}};
        // The samples whose cells are in the block lie in its cell box, within a voxel.
        worldBox(sm.layout.worldFromIndex, glm::dvec3(b.lo) - 1.0, glm::dvec3(b.hi) + 1.0, leaf.wlo, leaf.whi);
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

namespace {

// The walk's view of a unit's blocks (loaded through the cache; the caller moves their cursors).
struct UnitBlocks {
  UnitModality mod[kMaxModalities];
  std::shared_ptr<ResidentBlock> held[kMaxModalities];
  std::shared_ptr<FrameBlock> frameHeld[kMaxModalities];
};

// Reads the unit's blocks that hold a non-empty voxel (a block without one is never read: every
// sample in it is zero) and describes every block of the unit for the walk. With `sliceFrame` >= 0,
// the modalities flagged in `fromSlices` are read at that span frame from their frame files (as a
// copy per frame for those flagged in `copies`, nullptr: none).
void loadUnit(BlockCache& cache, const std::vector<StoredModality>& mods, const std::vector<Classifier>& classifiers,
              const OutOfCoreRenderer::Unit& u, int n, const int* modalitySpan, int frames, bool withActivity,
              const bool* fromSlices, int sliceFrame, const bool* copies, UnitBlocks& ub,
              std::int64_t& emptyBlocks) {
  for (int m = 0; m < n; ++m) {
    UnitModality& um = ub.mod[m];
    um.status = u.leaf[m];
    if (um.status < 0) continue;
    const StoredModality& sm = mods[std::size_t(m)];
    const BlockInfo& bi = sm.spans[std::size_t(modalitySpan[m])].blocks[std::size_t(u.leaf[m])];
    um.grid = sm.layout.dims;
    um.lo = bi.lo;
    um.hi = bi.hi;
    const Dims gc = CellGrid::cellDims(um.grid);
    const int gn[3] = {gc.x, gc.y, gc.z};
    for (int a = 0; a < 3; ++a) {
      um.boxLo[a] = bi.lo[a] <= 0 ? -std::numeric_limits<double>::infinity() : double(bi.lo[a]);
      um.boxHi[a] = bi.hi[a] >= gn[a] ? std::numeric_limits<double>::infinity() : double(bi.hi[a]);
    }
    um.changedAny = bi.changedAtStart;
    if (!bi.nonEmpty) {
      um.empty = true;
      ++emptyBlocks;
      continue;
    }
    um.classifier = &classifiers[std::size_t(m)];
    if (sliceFrame >= 0 && fromSlices[m]) {
      auto fb = copies && copies[m] ? cache.getFrameCopy(m, modalitySpan[m], u.leaf[m], sliceFrame)
                                    : cache.getFrame(m, modalitySpan[m], u.leaf[m], sliceFrame);
      um.type = fb->type();
      um.voxels = fb->dims();
      um.cells = CellGrid::cellDims(um.voxels);
      um.activity = &fb->activity();
      um.region = fb->region();
      um.data = fb->data();
      um.dead = !fb->anyLive();
      um.changed = fb->changedAtStart().empty() ? nullptr : fb->changedAtStart().data();
      ub.frameHeld[m] = std::move(fb);
      continue;
    }
    auto rb = cache.get(m, modalitySpan[m], u.leaf[m], frames, classifiers[std::size_t(m)], withActivity);
    um.type = rb->block.trl.type();
    um.voxels = rb->block.trl.dims();
    um.cells = CellGrid::cellDims(um.voxels);
    um.activity = &rb->activity;
    um.region = rb->region.get();
    ub.held[m] = std::move(rb);
  }
}

// Moves the unit's blocks to span frame t: a TRL block by its cursors, a frame block by reading
// its slice of t.
void seekUnit(BlockCache& cache, UnitBlocks& ub, const OutOfCoreRenderer::Unit& u, int n, const int* modalitySpan, int t,
              const bool* copies = nullptr) {
  for (int m = 0; m < n; ++m)
    if (ub.held[m]) {
      ub.held[m]->seek(t);
      ub.mod[m].data = ub.held[m]->block.trl.currentData();
      ub.mod[m].dead = ub.mod[m].activity && noCellLive(*ub.mod[m].activity);
    } else if (ub.frameHeld[m] && ub.frameHeld[m]->frame() != t) {
      ub.frameHeld[m] = copies && copies[m] ? cache.getFrameCopy(m, modalitySpan[m], u.leaf[m], t)
                                            : cache.getFrame(m, modalitySpan[m], u.leaf[m], t);
      ub.mod[m].data = ub.frameHeld[m]->data();
      ub.mod[m].activity = &ub.frameHeld[m]->activity();
      ub.mod[m].dead = !ub.frameHeld[m]->anyLive();
    }
}

// Whether a unit has work: a ray of its footprint that `pending(p)` (due, or not past its last
// sample) and `live(p)` (not opaque yet). Counts the skip in `stats` when it has none.
template <class Pending, class Live>
bool unitHasWork(const OutOfCoreRenderer::Unit& u, int width, const Pending& pending, const Live& live,
                 FrameStats& stats) {
  bool anyPending = false;
  for (int y = u.y0; y < u.y1; ++y)
    for (int x = u.x0; x < u.x1; ++x) {
      const std::size_t p = std::size_t(y) * std::size_t(width) + std::size_t(x);
      if (!pending(p)) continue;
      anyPending = true;
      if (live(p)) return true;
    }
  ++(anyPending ? stats.blocksSkippedOpaque : stats.blocksSkippedUnchanged);
  return false;
}

}  // namespace

void OutOfCoreRenderer::renderFrames(int first, int last, const FrameSink& sink) {
  const auto& mods = store_->modalities();
  const int n = int(mods.size()), w = camera_.width, h = camera_.height, tile = settings_.tileSize;
  const std::size_t pixels = std::size_t(w) * std::size_t(h);
  const bool bf = settings_.method == Method::BfSl1, refine = settings_.method == Method::CohSl3;
  std::vector<SampleRange> ranges(pixels * std::size_t(n));
  std::vector<int> next(pixels, INT_MAX);  // study frame of the pixel's next cast; INT_MAX: never
  std::vector<WalkState> state(pixels);
  std::vector<std::uint8_t> due(pixels, 0);
  Image image(w, h);
  int span = -1;
  auto rayOf = [&](int x, int y) {
    SceneRay r;
    for (int m = 0; m < n; ++m) r.modality[m] = views_[std::size_t(m)].ray(x, y);
    return r;
  };
  // SL3: a ray's ranges after its samples were walked at span frame `lt` (cast or probed).
  auto refineRanges = [&](std::size_t p, const WalkState& st) {
    SampleRange* rp = ranges.data() + p * std::size_t(n);
    for (int m = 0; m < n; ++m) {
      const SampleRange r = rp[m];
      const bool terminated = st.stop != INT_MAX;
      if (r.empty() || (terminated && st.stop < r.k0)) continue;
      const bool cut = terminated && st.stop < r.k1;
      SampleRange o;
      o.k0 = st.firstActive[m] != INT_MAX ? st.firstActive[m] : cut ? st.stop + 1 : r.k1 + 1;
      o.k1 = cut ? r.k1 : st.lastActive[m];
      rp[m] = o;
    }
  };
  // Across a span boundary the rays are probed (every time-varying modality read from frame files,
  // whose bases mark the cells that change at the span's start).
  bool canProbe = !bf;
  for (int m = 0; m < n; ++m) canProbe = canProbe && (mods[std::size_t(m)].frames == 1 || fromSlices_[m]);
  std::vector<std::uint8_t> probing;  // per pixel at a span's first frame: 1 probed, 2 kept its colour
  std::vector<WalkState> pst;
  int lastRendered = INT_MIN;
  for (int t = first; t <= last; ++t) {
    const auto start = std::chrono::steady_clock::now();
    const std::int64_t reads0 = cache_.reads(), bytes0 = cache_.bytesRead();
    FrameStats stats;
    stats.frame = t;
    stats.blocksRendered = 0;
    const int s = spanOf(t);
    const Span& sp = spans_[std::size_t(s)];
    const int lt = t - sp.first;
    if (s != span) {  // a span's first frame (or the first rendered): every ray from its SL1 range
      span = s;
      for (int m = 0; m < n; ++m)
        if (mods[std::size_t(m)].frames > 1) cache_.dropOtherSpans(m, sp.modalitySpan[m]);
      forEachTile(w, h, tile, settings_.threads, [&](int x0, int y0, int x1, int y1) {
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
            const SceneRay r = rayOf(x, y);
            SampleRange* rp = ranges.data() + p * std::size_t(n);
            for (int m = 0; m < n; ++m) rp[m] = views_[std::size_t(m)].sl1(r.modality[m], sp.sampleBox[m]);
            next[p] = t;
          }
      });
      // Following the previous span's last frame: a ray keeps its colour unless a sample it
      // composited then changes at this frame.
      probing.clear();
      if (canProbe && t == lastRendered + 1) {
        probing.assign(pixels, 0);
        pst.assign(pixels, WalkState{});
        for (std::size_t p = 0; p < pixels; ++p) {
          const SampleRange* rp = ranges.data() + p * std::size_t(n);
          if (noSamples(rp, n)) continue;
          probing[p] = 1;
          WalkState& st = pst[p];
          st.k = startOf(rp, n);
          st.stop = state[p].stop;
          st.next = sp.frames;
          for (int m = 0; m < n; ++m) st.firstActive[m] = INT_MAX, st.lastActive[m] = -1;
        }
        FrameStats unused;
        for (const Unit& u : sp.units) {
          if (!unitHasWork(u, w, [&](std::size_t p) { return probing[p] != 0; }, [&](std::size_t p) { return !pst[p].done; },
                           unused))
            continue;
          UnitBlocks ub;
          loadUnit(cache_, mods, classifiers_, u, n, sp.modalitySpan, sp.frames, true, fromSlices_, lt, nullptr, ub,
                   unused.blocksEmpty);
          seekUnit(cache_, ub, u, n, sp.modalitySpan, lt);
          forEachTileIn(u.x0, u.y0, u.x1, u.y1, tile, settings_.threads, [&](int x0, int y0, int x1, int y1) {
            for (int y = y0; y < y1; ++y)
              for (int x = x0; x < x1; ++x) {
                const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
                if (probing[p] && !pst[p].done) probe(ub.mod, n, rayOf(x, y), ranges.data() + p * std::size_t(n), pst[p]);
              }
          });
        }
        for (std::size_t p = 0; p < pixels; ++p) {
          if (!probing[p]) continue;
          const WalkState& st = pst[p];
          if (!st.done)
            throw std::logic_error("out-of-core rendering: a probed ray's samples were not all visited");
          if (st.changed) continue;  // due now
          next[p] = sp.first + std::min(st.next, sp.frames);
          probing[p] = 2;  // its ranges are refined with the frame's casts
        }
      }
    }
    lastRendered = t;
    beginCasts(pixels);
    for (std::size_t p = 0; p < pixels; ++p) {
      const SampleRange* rp = ranges.data() + p * std::size_t(n);
      due[p] = 0;
      if (noSamples(rp, n)) {
        if (next[p] == t) {  // nothing left to sample: transparent, nothing composited
          image.pixels[p] = {};
          state[p].stop = INT_MAX;
        }
        next[p] = INT_MAX;
        ++stats.raysMissed;
        continue;
      }
      if (!bf && next[p] != t) {
        ++stats.raysUnchanged;
        continue;
      }
      due[p] = 1;
      markCast(p);
      ++stats.raysCast;
      WalkState& st = state[p];
      st = WalkState{};
      st.k = startOf(rp, n);
      st.next = sp.frames;
      for (int m = 0; m < n; ++m) st.firstActive[m] = INT_MAX, st.lastActive[m] = -1;
    }
    std::int64_t samples = 0;
    for (const Unit& u : sp.units) {
      if (!unitHasWork(u, w, [&](std::size_t p) { return due[p] != 0; }, [&](std::size_t p) { return !state[p].done; },
                       stats))
        continue;
      ++stats.blocksRendered;
      UnitBlocks ub;
      loadUnit(cache_, mods, classifiers_, u, n, sp.modalitySpan, sp.frames, !bf, fromSlices_, lt, nullptr, ub,
               stats.blocksEmpty);
      seekUnit(cache_, ub, u, n, sp.modalitySpan, lt);
      forEachTileIn(u.x0, u.y0, u.x1, u.y1, tile, settings_.threads, [&](int x0, int y0, int x1, int y1) {
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
            if (!due[p] || state[p].done) continue;
            const SceneRay r = rayOf(x, y);
            const SampleRange* rp = ranges.data() + p * std::size_t(n);
            if (bf) walk<false>(ub.mod, n, fusion_, r, rp, settings_, lt, state[p]);
            else walk<true>(ub.mod, n, fusion_, r, rp, settings_, lt, state[p]);
          }
      });
    }
    for (std::size_t p = 0; p < pixels; ++p) {
      if (!due[p]) continue;
      const WalkState& st = state[p];
      if (!st.done)
        throw std::logic_error("out-of-core rendering: a ray's samples were not all visited (block order or footprint)");
      image.pixels[p] = st.acc;
      samples += st.samples;
      if (bf) {
        next[p] = t + 1;
        continue;
      }
      // Next cast: at the first relevant change, or at the next span's first frame.
      next[p] = sp.first + std::min(st.next, sp.frames);
      if (refine) refineRanges(p, st);
    }
    if (refine && !probing.empty())
      for (std::size_t p = 0; p < pixels; ++p)
        if (probing[p] == 2) refineRanges(p, pst[p]);
    probing.clear();
    stats.samples = samples;
    stats.tbufferBytes = std::int64_t(pixels * (sizeof(int) + std::size_t(n) * sizeof(SampleRange)));
    stats.blocksRead = cache_.reads() - reads0;
    stats.bytesRead = cache_.bytesRead() - bytes0;
    stats.residentBytes = std::int64_t(cache_.residentBytes());
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    sink(t, image, stats);
  }
}

void OutOfCoreRenderer::renderSimul(int first, int last, const FrameSink& sink) {
  const auto& mods = store_->modalities();
  const int n = int(mods.size()), w = camera_.width, h = camera_.height, tile = settings_.tileSize;
  const std::size_t pixels = std::size_t(w) * std::size_t(h);
  auto rayOf = [&](int x, int y) {
    SceneRay r;
    for (int m = 0; m < n; ++m) r.modality[m] = views_[std::size_t(m)].ray(x, y);
    return r;
  };
  std::vector<SampleRange> ranges(pixels * std::size_t(n));
  std::vector<int> kAt(pixels), kOut(pixels);   // the ray's next sample before / after the unit
  std::vector<std::uint8_t> finished(pixels), finishedOut(pixels);
  std::vector<Rgba> prevIn(pixels), prevOut(pixels);  // the unit's run at the frame before
  std::vector<int> prevFrame(pixels), runNext(pixels);
  std::vector<std::uint8_t> prevDone(pixels);
  std::vector<Rgba> acc;
  std::vector<std::uint8_t> done, cast;
  std::vector<std::uint32_t> unitPixels;
  {
    int longest = 1;
    for (const Span& sp : spans_) longest = std::max(longest, sp.frames);
    acc.reserve(pixels * std::size_t(longest));
    done.reserve(pixels * std::size_t(longest));
    cast.reserve(pixels * std::size_t(longest));
  }
  for (int s = spanOf(first); s <= spanOf(last); ++s) {
    const auto start = std::chrono::steady_clock::now();
    const std::int64_t reads0 = cache_.reads(), bytes0 = cache_.bytesRead();
    const Span& sp = spans_[std::size_t(s)];
    const int L = sp.frames;
    for (int m = 0; m < n; ++m)
      if (mods[std::size_t(m)].frames > 1) cache_.dropOtherSpans(m, sp.modalitySpan[m]);
    const int t0 = std::max(first, sp.first) - sp.first, t1 = std::min(last, sp.first + L - 1) - sp.first;
    // Per pixel and span frame (allocated once for the longest span: no page faults per span).
    acc.assign(pixels * std::size_t(L), Rgba{});
    done.assign(pixels * std::size_t(L), 0);
    cast.assign(pixels * std::size_t(L), 0);
    std::vector<std::atomic<std::int64_t>> samplesAt(static_cast<std::size_t>(L));
    FrameStats spanStats;
    spanStats.blocksRendered = 0;
    std::vector<std::vector<int>> uses(static_cast<std::size_t>(n));  // per modality and block: units holding it
    for (int m = 0; m < n; ++m) uses[std::size_t(m)].assign(mods[std::size_t(m)].spans[std::size_t(sp.modalitySpan[m])].blocks.size(), 0);
    for (const Unit& u : sp.units)
      for (int m = 0; m < n; ++m)
        if (u.leaf[m] >= 0) ++uses[std::size_t(m)][std::size_t(u.leaf[m])];
    forEachTile(w, h, tile, settings_.threads, [&](int x0, int y0, int x1, int y1) {
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
          const SceneRay r = rayOf(x, y);
          SampleRange* rp = ranges.data() + p * std::size_t(n);
          for (int m = 0; m < n; ++m) rp[m] = views_[std::size_t(m)].sl1(r.modality[m], sp.sampleBox[m]);
          kAt[p] = startOf(rp, n);
          finished[p] = kAt[p] == INT_MAX;
        }
    });
    for (const Unit& u : sp.units) {
      const auto liveAtSomeFrame = [&](std::size_t p) {
        for (int lt = t0; lt <= t1; ++lt)
          if (!done[std::size_t(lt) * pixels + p]) return true;
        return false;
      };
      if (!unitHasWork(u, w, [&](std::size_t p) { return !finished[p]; }, liveAtSomeFrame, spanStats)) continue;
      ++spanStats.blocksRendered;
      UnitBlocks ub;
      // A block several units share goes through every frame once per unit. When its slices are
      // large against the block (most voxels change), a copy per frame costs less than reading
      // them again; else they are read again.
      bool copies[kMaxModalities] = {};
      for (int m = 0; m < n; ++m) {
        if (u.leaf[m] < 0 || uses[std::size_t(m)][std::size_t(u.leaf[m])] < 2) continue;
        const BlockInfo& b = mods[std::size_t(m)].spans[std::size_t(sp.modalitySpan[m])].blocks[std::size_t(u.leaf[m])];
        copies[m] = b.base && b.slices[std::size_t(t0)].rawBytes * 4 > b.base->rawBytes;
      }
      loadUnit(cache_, mods, classifiers_, u, n, sp.modalitySpan, L, true, fromSlices_, t0, copies, ub,
               spanStats.blocksEmpty);
      // The footprint's rays not past their last sample: the frames below go through these only.
      unitPixels.clear();
      for (int y = u.y0; y < u.y1; ++y)
        for (int x = u.x0; x < u.x1; ++x) {
          const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
          prevFrame[p] = INT_MIN;
          kOut[p] = kAt[p];
          finishedOut[p] = finished[p];
          if (!finished[p]) unitPixels.push_back(std::uint32_t(p));
        }
      const int count = int(unitPixels.size());
      for (int lt = t0; lt <= t1; ++lt) {
        seekUnit(cache_, ub, u, n, sp.modalitySpan, lt, copies);
        // Chunks of the list for the threads; a short list runs on this thread.
        forEachTile(count, 1, 256, count < 1024 ? 1 : settings_.threads, [&](int i0, int, int i1, int) {
          std::int64_t tileSamples = 0;
          for (int i = i0; i < i1; ++i) {
            const std::size_t p = unitPixels[std::size_t(i)];
            const int x = int(p % std::size_t(w)), y = int(p / std::size_t(w));
            const std::size_t q = std::size_t(lt) * pixels + p;
            if (done[q]) continue;
            const Rgba in = acc[q];
            // The run gives the same colour as at the frame before when the colour in front of it
            // is the same and none of its samples changed since.
            if (prevFrame[p] == lt - 1 && lt < runNext[p] && std::memcmp(&in, &prevIn[p], sizeof in) == 0) {
              acc[q] = prevOut[p];
              done[q] = prevDone[p];
              prevFrame[p] = lt;
              continue;
            }
            WalkState st;
            st.acc = in;
            st.k = kAt[p];
            st.next = L;
            for (int m = 0; m < n; ++m) st.firstActive[m] = INT_MAX, st.lastActive[m] = -1;
            walk<true>(ub.mod, n, fusion_, rayOf(x, y), ranges.data() + p * std::size_t(n), settings_, lt, st);
            cast[q] = 1;
            tileSamples += st.samples;
            acc[q] = st.acc;
            const bool opaque = st.done && st.stop != INT_MAX;
            done[q] = opaque;
            prevIn[p] = in;
            prevOut[p] = st.acc;
            prevDone[p] = opaque;
            prevFrame[p] = lt;
            runNext[p] = st.next;
            if (!opaque) {
              kOut[p] = st.k;
              finishedOut[p] = st.done;
            }
          }
          samplesAt[std::size_t(lt)] += tileSamples;
        });
      }
      for (int y = u.y0; y < u.y1; ++y)
        for (int x = u.x0; x < u.x1; ++x) {
          const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
          kAt[p] = kOut[p];
          finished[p] = finishedOut[p];
        }
    }
    const double spanSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    Image image(w, h);
    for (int lt = t0; lt <= t1; ++lt) {
      FrameStats stats = spanStats;
      stats.frame = sp.first + lt;
      stats.samples = samplesAt[std::size_t(lt)];
      beginCasts(pixels);
      for (std::size_t p = 0; p < pixels; ++p) {
        const std::size_t q = std::size_t(lt) * pixels + p;
        image.pixels[p] = acc[q];
        if (cast[q]) {
          ++stats.raysCast;
          markCast(p);
        } else if (noSamples(ranges.data() + p * std::size_t(n), n)) {
          ++stats.raysMissed;
        } else {
          ++stats.raysUnchanged;
        }
      }
      // The span's work is reported with its first frame rendered.
      stats.seconds = lt == t0 ? spanSeconds : 0.0;
      if (lt != t0) stats.blocksRendered = stats.blocksSkippedOpaque = stats.blocksSkippedUnchanged = 0;
      stats.blocksRead = lt == t0 ? cache_.reads() - reads0 : 0;
      stats.bytesRead = lt == t0 ? cache_.bytesRead() - bytes0 : 0;
      stats.residentBytes = std::int64_t(cache_.residentBytes());
      sink(sp.first + lt, image, stats);
    }
  }
}

}  // namespace tvcast
