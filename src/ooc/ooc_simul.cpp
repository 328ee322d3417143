// OutOfCoreRenderer's Simul: per time span, every frame of the span rendered through one unit's
// blocks before the next unit; a ray's run through a unit is recast only when the colour in front
// of it or one of its samples changed.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cstring>
#include <optional>

#include "core/large_allocator.h"
#include "core/seconds_since.h"
#include "ooc/ooc_renderer.h"

namespace tvcast {

// Simul's per-pixel state over a span of L frames.
struct OutOfCoreRenderer::SimulRays {
  // The per-frame arrays (acc, done, cast) reserved once for every pixel over the longest span: no
  // page faults per span, and huge pages for the first (LargeVector).
  SimulRays(std::size_t pixels, int modalities, int longestSpan)
      : ranges(pixels * std::size_t(modalities)), kAt(pixels), kOut(pixels), finished(pixels), finishedOut(pixels),
        prevIn(pixels), prevOut(pixels), prevFrame(pixels), runNext(pixels), prevDone(pixels), slot(pixels) {
    acc.reserve(pixels * std::size_t(longestSpan));
    done.reserve(pixels * std::size_t(longestSpan));
    cast.reserve(pixels * std::size_t(longestSpan));
  }
  LargeVector<SampleRange> ranges;            // pixel p, modality m at p * modalities + m: SL1
  std::vector<int> kAt, kOut;                 // the ray's next sample before / after the unit
  std::vector<std::uint8_t> finished, finishedOut;
  LargeVector<Rgba> prevIn, prevOut;          // the unit's run at the frame before
  std::vector<int> prevFrame, runNext;
  std::vector<std::uint8_t> prevDone;
  // Per span frame and pixel with samples in the span, at at(lt, p): a pixel without is never cast.
  LargeVector<Rgba> acc;
  LargeVector<std::uint8_t> done, cast;
  std::vector<int> slot;  // per pixel its place among the span's pixels with samples, -1: none
  std::size_t slots = 0;
  std::size_t at(int lt, std::size_t p) const { return std::size_t(lt) * slots + std::size_t(slot[p]); }
  std::vector<std::uint32_t> unitPixels;
  std::vector<std::atomic<std::int64_t>> samplesAt;  // per span frame
};

void OutOfCoreRenderer::renderSimul(int first, int last, const FrameSink& sink) {
  const auto& mods = store_->modalities();
  const int n = int(mods.size());
  const std::size_t pixels = std::size_t(camera_.width) * std::size_t(camera_.height);
  int longest = 1;
  for (const Span& sp : spans_) longest = std::max(longest, sp.frames);
  SimulRays rays(pixels, n, longest);
  for (int s = spanOf(first); s <= spanOf(last); ++s) {
    const auto start = std::chrono::steady_clock::now();
    const std::int64_t reads0 = cache_.reads(), bytes0 = cache_.bytesRead(), copies0 = cache_.copies();
    const Span& sp = spans_[std::size_t(s)];
    const int L = sp.frames;
    for (int m = 0; m < n; ++m)
      if (mods[std::size_t(m)].frames > 1) cache_.dropOtherSpans(m, sp.modalitySpan[m]);
    const int t0 = std::max(first, sp.first) - sp.first, t1 = std::min(last, sp.first + L - 1) - sp.first;
    rays.samplesAt = std::vector<std::atomic<std::int64_t>>(static_cast<std::size_t>(L));
    FrameStats spanStats;
    spanStats.blocksRendered = 0;
    std::vector<std::vector<int>> uses(static_cast<std::size_t>(n));  // per modality and block: units holding it
    for (int m = 0; m < n; ++m) uses[std::size_t(m)].assign(mods[std::size_t(m)].spans[std::size_t(sp.modalitySpan[m])].blocks.size(), 0);
    for (const Unit& u : sp.units)
      for (int m = 0; m < n; ++m)
        if (u.leaf[m] >= 0) ++uses[std::size_t(m)][std::size_t(u.leaf[m])];
    sl1Ranges(sp, rays.ranges, [&](std::size_t p, const SampleRange* rp) {
      rays.kAt[p] = startOf(rp, n);
      rays.finished[p] = rays.kAt[p] == INT_MAX;
    });
    rays.slots = 0;
    for (std::size_t p = 0; p < pixels; ++p) rays.slot[p] = rays.finished[p] ? -1 : int(rays.slots++);
    rays.acc.assign(rays.slots * std::size_t(L), Rgba{});
    rays.done.assign(rays.slots * std::size_t(L), 0);
    rays.cast.assign(rays.slots * std::size_t(L), 0);
    std::vector<std::vector<int>> unitsLeft = uses;  // per modality and block: units still to render
    prepareUnits(sp, t0, [&](const Unit& u) {
      return anyPixelOf(u, camera_.width, [&](std::size_t p) { return !rays.finished[p]; });
    });
    for (const Unit& u : sp.units) simulUnit(u, sp, t0, t1, uses, unitsLeft, rays, spanStats);
    const double spanSeconds = secondsSince(start);
    spanStats.blockCopies = cache_.copies() - copies0;
    emitSimulFrames(sp, t0, t1, rays, spanStats, spanSeconds, reads0, bytes0, sink);
  }
}

bool OutOfCoreRenderer::simulTogether(const Unit& u, const Span& sp, int t0, int t1,
                                      const std::vector<std::vector<int>>& uses, bool* copies) const {
  const auto& mods = store_->modalities();
  const int n = int(mods.size());
  // Together, every frame of each time-varying block is held at once: a copy per frame after the
  // first (BlockCache's estimate: twice its base's bytes each). They are made in parallel and each
  // ray goes through its frames in turn. That needs its frame copies to fit a quarter of the
  // budget, and no block whose TRL would have to be moved frame by frame.
  std::uint64_t together = 0;
  bool trlSeeks = false;
  for (int m = 0; m < n; ++m) {
    if (u.leaf[m] < 0) continue;
    const BlockInfo& b = mods[std::size_t(m)].spans[std::size_t(sp.modalitySpan[m])].blocks[std::size_t(u.leaf[m])];
    if (!b.nonEmpty) continue;
    if (!fromSlices_[m]) {
      trlSeeks = trlSeeks || mods[std::size_t(m)].frames > 1;
      continue;
    }
    if (b.base) together += std::uint64_t(t1 - t0) * b.base->rawBytes * 2;
  }
  if (t1 > t0 && !trlSeeks && together <= cache_.budget() / 4) return true;
  // One frame at a time. A block several units share goes through every frame once per unit.
  // Without copies each unit after the first rewinds it, reading the span's slices again; a copy per
  // frame (kept in the cache for the other units) copies about twice its base's bytes per frame,
  // once per span. Copies are kept when they cost fewer bytes than the rewinds, and the span's copies
  // of the block take at most a quarter of the budget.
  for (int m = 0; m < n; ++m) {
    copies[m] = false;
    const int sharing = u.leaf[m] < 0 ? 0 : uses[std::size_t(m)][std::size_t(u.leaf[m])];  // units holding it
    if (sharing < 2) continue;
    const BlockInfo& b = mods[std::size_t(m)].spans[std::size_t(sp.modalitySpan[m])].blocks[std::size_t(u.leaf[m])];
    if (!b.base) continue;
    std::uint64_t rewind = b.base->rawBytes;  // bytes read and applied per rewind
    for (int lt = t0; lt <= t1; ++lt) rewind += b.slices[std::size_t(lt)].rawBytes;
    const std::uint64_t copyBytes = std::uint64_t(t1 - t0 + 1) * b.base->rawBytes * 2;  // BlockCache's estimate
    copies[m] = std::uint64_t(sharing - 1) * rewind > copyBytes && copyBytes <= cache_.budget() / 4;
  }
  return false;
}

// Span frames t0..t1 of every ray of the unit's footprint not past its last sample, through the
// unit's blocks.
void OutOfCoreRenderer::simulUnit(const Unit& u, const Span& sp, int t0, int t1,
                                  const std::vector<std::vector<int>>& uses, std::vector<std::vector<int>>& unitsLeft,
                                  SimulRays& rays, FrameStats& spanStats) {
  const auto& mods = store_->modalities();
  const int n = int(mods.size()), w = camera_.width;
  // After the unit, the frame copies of a block no later unit holds are dropped.
  struct Release {
    OutOfCoreRenderer& r;
    const Unit& u;
    const Span& sp;
    std::vector<std::vector<int>>& left;
    ~Release() {
      for (int m = 0; m < int(r.views_.size()); ++m)
        if (u.leaf[m] >= 0 && --left[std::size_t(m)][std::size_t(u.leaf[m])] == 0)
          r.cache_.dropFrameCopies(m, sp.modalitySpan[m], u.leaf[m]);
    }
  } release{*this, u, sp, unitsLeft};
  const auto liveAtSomeFrame = [&](std::size_t p) {
    for (int lt = t0; lt <= t1; ++lt)
      if (!rays.done[rays.at(lt, p)]) return true;
    return false;
  };
  if (!unitHasWork(u, w, [&](std::size_t p) { return !rays.finished[p]; }, liveAtSomeFrame, spanStats)) return;
  ++spanStats.blocksRendered;
  bool copies[kMaxModalities] = {};
  const bool together = simulTogether(u, sp, t0, t1, uses, copies);
  UnitBlocks ub;
  loadUnit(cache_, mods, classifiers_, shaders_, regions_, u, n, sp.modalitySpan, sp.frames, true, fromSlices_, t0,
           together ? nullptr : copies, ub, spanStats.blocksEmpty);
  // The footprint's rays not past their last sample: the frames below go through these only.
  rays.unitPixels.clear();
  for (int y = u.y0; y < u.y1; ++y)
    for (int x = u.x0; x < u.x1; ++x) {
      const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
      rays.prevFrame[p] = INT_MIN;
      rays.kOut[p] = rays.kAt[p];
      rays.finishedOut[p] = rays.finished[p];
      if (!rays.finished[p]) rays.unitPixels.push_back(std::uint32_t(p));
    }
  if (together) {
    // A static modality's block (a TRL) is at every frame as at t0.
    seekUnit(cache_, ub, u, n, sp.modalitySpan, t0);
    std::vector<UnitBlocks> ubs(std::size_t(t1 - t0 + 1), ub);  // span frame t0 + i at i
    for (int m = 0; m < n; ++m) {
      if (!ub.frameHeld[m]) continue;
      const auto states = cache_.getFrameCopies(m, sp.modalitySpan[m], u.leaf[m], t0 + 1, t1);
      for (std::size_t i = 0; i < states.size(); ++i) holdFrame(ubs[i + 1], m, states[i]);
    }
    simulUnitFrames(ubs, t0, t1, sp.frames, rays);
  } else {
    for (int lt = t0; lt <= t1; ++lt) {
      seekUnit(cache_, ub, u, n, sp.modalitySpan, lt, copies);
      simulUnitFrame(ub, lt, sp.frames, rays);
    }
  }
  for (int y = u.y0; y < u.y1; ++y)
    for (int x = u.x0; x < u.x1; ++x) {
      const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
      rays.kAt[p] = rays.kOut[p];
      rays.finished[p] = rays.finishedOut[p];
    }
}

int OutOfCoreRenderer::simulStep(const UnitBlocks& ub, std::size_t p, int lt, int L, SimulRays& rays,
                                 SceneRay& ray, bool& raySet) const {
  const int n = int(views_.size()), w = camera_.width;
  const std::size_t q = rays.at(lt, p);
  if (rays.done[q]) return 0;
  const Rgba in = rays.acc[q];
  // The run gives the same colour as at the frame before when the colour in front of it is the
  // same and none of its samples changed since.
  if (rays.prevFrame[p] == lt - 1 && lt < rays.runNext[p] && std::memcmp(&in, &rays.prevIn[p], sizeof in) == 0) {
    rays.acc[q] = rays.prevOut[p];
    rays.done[q] = rays.prevDone[p];
    rays.prevFrame[p] = lt;
    return 0;
  }
  if (!raySet) setRay(int(p % std::size_t(w)), int(p / std::size_t(w)), ray);
  raySet = true;
  WalkState st;
  st.acc = in;
  st.k = rays.kAt[p];
  st.next = L;
  st.activeSpans = false;  // only the run's next change is kept
  walk<true>(ub.mod, n, fusion_, ray, rays.ranges.data() + p * std::size_t(n), settings_, lt, st);
  rays.cast[q] = 1;
  rays.acc[q] = st.acc;
  const bool opaque = st.done && st.stop != INT_MAX;
  rays.done[q] = opaque;
  rays.prevIn[p] = in;
  rays.prevOut[p] = st.acc;
  rays.prevDone[p] = opaque;
  rays.prevFrame[p] = lt;
  rays.runNext[p] = st.next;
  if (!opaque) {
    rays.kOut[p] = st.k;
    rays.finishedOut[p] = st.done;
  }
  return st.samples;
}

// Span frame lt of the unit's rays (rays.unitPixels): a run through the unit is recast only when
// the colour in front of it or one of its samples changed since the frame before.
void OutOfCoreRenderer::simulUnitFrame(const UnitBlocks& ub, int lt, int L, SimulRays& rays) {
  const int count = int(rays.unitPixels.size());
  // Chunks of the list for the threads; a short list runs on this thread.
  forEachTile(count, 1, 256, count < 1024 ? 1 : settings_.threads, [&](int i0, int, int i1, int) {
    std::int64_t tileSamples = 0;
    SceneRay ray;  // the tile's, set per pixel (as it is needed)
    for (int i = i0; i < i1; ++i) {
      bool raySet = false;
      tileSamples += simulStep(ub, rays.unitPixels[std::size_t(i)], lt, L, rays, ray, raySet);
    }
    rays.samplesAt[std::size_t(lt)] += tileSamples;
  });
}

// Span frames t0..t1 of the unit's rays, each ray through its frames in turn (ubs[lt - t0]: the
// blocks at span frame lt): its ray is computed once, and the threads share out rays, not frames.
void OutOfCoreRenderer::simulUnitFrames(const std::vector<UnitBlocks>& ubs, int t0, int t1, int L, SimulRays& rays) {
  const int count = int(rays.unitPixels.size());
  forEachTile(count, 1, 64, count < 128 ? 1 : settings_.threads, [&](int i0, int, int i1, int) {
    std::vector<std::int64_t> samples(std::size_t(t1 - t0 + 1), 0);  // per span frame from t0
    SceneRay ray;  // the tile's, set per pixel (as it is needed)
    for (int i = i0; i < i1; ++i) {
      bool raySet = false;
      for (int lt = t0; lt <= t1; ++lt)
        samples[std::size_t(lt - t0)] +=
            simulStep(ubs[std::size_t(lt - t0)], rays.unitPixels[std::size_t(i)], lt, L, rays, ray, raySet);
    }
    for (int lt = t0; lt <= t1; ++lt) rays.samplesAt[std::size_t(lt)] += samples[std::size_t(lt - t0)];
  });
}

// The span's frames t0..t1 to the sink; the span's work is reported with its first frame.
void OutOfCoreRenderer::emitSimulFrames(const Span& sp, int t0, int t1, const SimulRays& rays,
                                        const FrameStats& spanStats, double spanSeconds, std::int64_t reads0,
                                        std::int64_t bytes0, const FrameSink& sink) {
  const int n = int(views_.size());
  const std::size_t pixels = std::size_t(camera_.width) * std::size_t(camera_.height);
  // A pixel without samples in the span is transparent at every frame (finishRayWith of nothing
  // composited): set once; the frames then visit the span's other pixels only.
  Image image(camera_.width, camera_.height);
  std::vector<std::uint32_t> withSamples;
  withSamples.reserve(rays.slots);
  for (std::size_t p = 0; p < pixels; ++p)
    if (rays.slot[p] >= 0) withSamples.push_back(std::uint32_t(p));
  const auto classifierOf = [&](int m) -> const Classifier& { return classifiers_[std::size_t(m)]; };
  for (int lt = t0; lt <= t1; ++lt) {
    FrameStats stats = spanStats;
    stats.frame = sp.first + lt;
    stats.samples = rays.samplesAt[std::size_t(lt)];
    stats.raysMissed = std::int64_t(pixels - withSamples.size());
    beginCasts(pixels);
    for (const std::uint32_t p : withSamples) {
      const std::size_t q = rays.at(lt, p);
      image.pixels[p] = finishRayWith(n, fusion_, rays.acc[q], settings_.compositing, classifierOf);
      if (rays.cast[q]) {
        ++stats.raysCast;
        markCast(p);
      } else {
        ++stats.raysUnchanged;
      }
    }
    stats.seconds = lt == t0 ? spanSeconds : 0.0;
    if (lt != t0) stats.blocksRendered = stats.blocksSkippedOpaque = stats.blocksSkippedUnchanged = stats.blockCopies = 0;
    stats.blocksRead = lt == t0 ? cache_.reads() - reads0 : 0;
    stats.bytesRead = lt == t0 ? cache_.bytesRead() - bytes0 : 0;
    stats.residentBytes = std::int64_t(cache_.residentBytes());
    sink(sp.first + lt, image, stats);
  }
}

}  // namespace tvcast
