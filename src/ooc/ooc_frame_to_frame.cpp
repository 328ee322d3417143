// OutOfCoreRenderer's frame-to-frame methods: bf-sl1, coh-sl1 and coh-sl3 out of core, frame by
// frame, each frame through the span's units front to back.
#include <algorithm>
#include <chrono>
#include <climits>
#include <stdexcept>

#include "core/large_allocator.h"
#include "core/seconds_since.h"
#include "ooc/ooc_renderer.h"

namespace tvcast {

// The T-Buffer out of core, per pixel: its sample ranges (SL1, refined by SL3), the study frame of
// its next cast (INT_MAX: never), its walk at the frame being cast and whether it is due; at a
// span's first frame, which rays are probed (1) or kept their colour (2), with their probes.
struct OutOfCoreRenderer::FrameRays {
  FrameRays(std::size_t pixels, int modalities)
      : ranges(pixels * std::size_t(modalities)), next(pixels, INT_MAX), state(pixels), due(pixels, 0) {}
  // The arrays of tens of MB on huge pages (LargeVector): a span's first frame touches them all.
  LargeVector<SampleRange> ranges;  // pixel p, modality m at p * modalities + m
  std::vector<int> next;
  LargeVector<WalkState> state;
  std::vector<std::uint8_t> due;
  std::vector<std::uint8_t> probing;
  LargeVector<WalkState> probes;
  int lastRendered = INT_MIN;
  bool canProbe = false;  // rays are probed across a span boundary
};

namespace {

void startWalk(WalkState& st, const SampleRange* ranges, int n, int spanFrames) {
  st.k = startOf(ranges, n);
  st.next = spanFrames;
  for (int m = 0; m < n; ++m) st.firstActive[m] = INT_MAX, st.lastActive[m] = -1;
}

}  // namespace

void OutOfCoreRenderer::renderFrames(int first, int last, const FrameSink& sink) {
  const auto& mods = store_->modalities();
  const int n = int(mods.size());
  FrameRays rays(std::size_t(camera_.width) * std::size_t(camera_.height), n);
  // Across a span boundary the rays are probed (every time-varying modality read from frame files,
  // whose bases mark the cells that change at the span's start).
  rays.canProbe = settings_.method != Method::BfSl1;
  for (int m = 0; m < n; ++m) rays.canProbe = rays.canProbe && (mods[std::size_t(m)].frames == 1 || fromSlices_[m]);
  Image image(camera_.width, camera_.height);
  int span = -1;
  for (int t = first; t <= last; ++t) {
    const auto start = std::chrono::steady_clock::now();
    const std::int64_t reads0 = cache_.reads(), bytes0 = cache_.bytesRead();
    FrameStats stats;
    stats.frame = t;
    stats.blocksRendered = 0;
    const int s = spanOf(t);
    const Span& sp = spans_[std::size_t(s)];
    if (s != span) {
      span = s;
      startSpan(t, sp, rays);
    }
    rays.lastRendered = t;
    selectDueRays(t, sp, rays, image, stats);
    walkDueRays(sp, t - sp.first, rays, stats);
    finishDueRays(t, sp, rays, image, stats);
    stats.tbufferBytes = std::int64_t(rays.next.size() * (sizeof(int) + std::size_t(n) * sizeof(SampleRange)));
    stats.blocksRead = cache_.reads() - reads0;
    stats.bytesRead = cache_.bytesRead() - bytes0;
    stats.residentBytes = std::int64_t(cache_.residentBytes());
    stats.seconds = secondsSince(start);
    sink(t, image, stats);
  }
}

// A span's first frame (or the first rendered): every ray from its SL1 range, due now; following
// the previous span's last frame, the rays are probed.
void OutOfCoreRenderer::startSpan(int t, const Span& sp, FrameRays& rays) {
  const auto& mods = store_->modalities();
  for (std::size_t m = 0; m < mods.size(); ++m)
    if (mods[m].frames > 1) cache_.dropOtherSpans(int(m), sp.modalitySpan[m]);
  sl1Ranges(sp, rays.ranges, [&](std::size_t p, const SampleRange*) { rays.next[p] = t; });
  rays.probing.clear();
  if (rays.canProbe && t == rays.lastRendered + 1) probeSpanStart(sp, rays);
}

// Following the previous span's last frame: a ray keeps its colour unless a sample it composited
// then changes at this frame (docs/out-of-core.md); it is then due at its next relevant change.
void OutOfCoreRenderer::probeSpanStart(const Span& sp, FrameRays& rays) {
  const auto& mods = store_->modalities();
  const int n = int(mods.size()), w = camera_.width;
  const std::size_t pixels = std::size_t(w) * std::size_t(camera_.height);
  rays.probing.assign(pixels, 0);
  // A probe is read only where rays.probing is set: only those are written (72 bytes a pixel).
  rays.probes.resize(pixels);
  for (std::size_t p = 0; p < pixels; ++p) {
    const SampleRange* rp = rays.ranges.data() + p * std::size_t(n);
    if (noSamples(rp, n)) continue;
    rays.probing[p] = 1;
    WalkState& st = rays.probes[p];
    st = WalkState{};
    startWalk(st, rp, n, sp.frames);
    st.stop = rays.state[p].stop;
  }
  FrameStats unused;
  const auto probed = [&](std::size_t p) { return rays.probing[p] != 0; };
  const std::vector<std::uint8_t> withProbes =
      prepareUnits(sp, 0, [&](const Unit& u) { return anyPixelOf(u, w, probed); });
  for (std::size_t i = 0; i < sp.units.size(); ++i) {
    const Unit& u = sp.units[i];
    if (!withProbes[i] || !unitHasWork(u, w, probed, [&](std::size_t p) { return !rays.probes[p].done; }, unused))
      continue;
    UnitBlocks ub;
    loadUnit(cache_, mods, classifiers_, shaders_, regions_, u, n, sp.modalitySpan, sp.frames, true, fromSlices_, 0, nullptr, ub,
             unused.blocksEmpty);
    seekUnit(cache_, ub, u, n, sp.modalitySpan, 0);
    forEachTileIn(u.x0, u.y0, u.x1, u.y1, settings_.tileSize, settings_.threads, [&](int x0, int y0, int x1, int y1) {
      SceneRay r;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
          if (!rays.probing[p] || rays.probes[p].done) continue;
          setRay(x, y, r);
          probe(ub.mod, n, r, rays.ranges.data() + p * std::size_t(n), rays.probes[p]);
        }
    });
  }
  for (std::size_t p = 0; p < pixels; ++p) {
    if (!rays.probing[p]) continue;
    const WalkState& st = rays.probes[p];
    if (!st.done) throw std::logic_error("out-of-core rendering: a probed ray's samples were not all visited");
    if (st.changed) continue;  // due now
    rays.next[p] = sp.first + std::min(st.next, sp.frames);
    rays.probing[p] = 2;  // its ranges are refined with the frame's casts
  }
}

// The rays due at frame t (every ray with samples, for brute force) start their walk; a due ray
// left nothing to sample is transparent.
void OutOfCoreRenderer::selectDueRays(int t, const Span& sp, FrameRays& rays, Image& image, FrameStats& stats) {
  const int n = int(views_.size());
  const bool bf = settings_.method == Method::BfSl1;
  const std::size_t pixels = rays.due.size();
  beginCasts(pixels);
  for (std::size_t p = 0; p < pixels; ++p) {
    const SampleRange* rp = rays.ranges.data() + p * std::size_t(n);
    rays.due[p] = 0;
    if (noSamples(rp, n)) {
      if (rays.next[p] == t) {  // nothing left to sample: transparent, nothing composited
        image.pixels[p] = {};
        rays.state[p].stop = INT_MAX;
      }
      rays.next[p] = INT_MAX;
      ++stats.raysMissed;
      continue;
    }
    if (!bf && rays.next[p] != t) {
      ++stats.raysUnchanged;
      continue;
    }
    rays.due[p] = 1;
    markCast(p);
    ++stats.raysCast;
    WalkState& st = rays.state[p];
    st = WalkState{};
    startWalk(st, rp, n, sp.frames);
    st.activeSpans = settings_.method == Method::CohSl3;  // SL3 refines the ranges with them
  }
}

// The due rays walk the span's units front to back, at span frame lt.
void OutOfCoreRenderer::walkDueRays(const Span& sp, int lt, FrameRays& rays, FrameStats& stats) {
  const auto& mods = store_->modalities();
  const int n = int(mods.size()), w = camera_.width;
  const bool bf = settings_.method == Method::BfSl1;
  const auto due = [&](std::size_t p) { return rays.due[p] != 0; };
  const std::vector<std::uint8_t> withDue = prepareUnits(sp, lt, [&](const Unit& u) { return anyPixelOf(u, w, due); });
  for (std::size_t i = 0; i < sp.units.size(); ++i) {
    const Unit& u = sp.units[i];
    // A unit without a due ray (the preparation looked) is skipped as unitHasWork would count it.
    if (!withDue[i]) {
      ++stats.blocksSkippedUnchanged;
      continue;
    }
    if (!unitHasWork(u, w, due, [&](std::size_t p) { return !rays.state[p].done; }, stats)) continue;
    ++stats.blocksRendered;
    UnitBlocks ub;
    loadUnit(cache_, mods, classifiers_, shaders_, regions_, u, n, sp.modalitySpan, sp.frames, !bf, fromSlices_, lt, nullptr, ub,
             stats.blocksEmpty);
    seekUnit(cache_, ub, u, n, sp.modalitySpan, lt);
    forEachTileIn(u.x0, u.y0, u.x1, u.y1, settings_.tileSize, settings_.threads, [&](int x0, int y0, int x1, int y1) {
      SceneRay r;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
          if (!rays.due[p] || rays.state[p].done) continue;
          setRay(x, y, r);
          const SampleRange* rp = rays.ranges.data() + p * std::size_t(n);
          if (bf) walk<false>(ub.mod, n, fusion_, r, rp, settings_, lt, rays.state[p]);
          else walk<true>(ub.mod, n, fusion_, r, rp, settings_, lt, rays.state[p]);
        }
    });
  }
}

// The due rays' colours, and when each is cast next: at its first relevant change, or at the
// next span's first frame (brute force: the next frame). SL3 refines their ranges, and those of
// the rays a probe kept.
void OutOfCoreRenderer::finishDueRays(int t, const Span& sp, FrameRays& rays, Image& image, FrameStats& stats) {
  const int n = int(views_.size());
  const bool bf = settings_.method == Method::BfSl1, refine = settings_.method == Method::CohSl3;
  auto refineRanges = [&](std::size_t p, const WalkState& st) {
    SampleRange* rp = rays.ranges.data() + p * std::size_t(n);
    for (int m = 0; m < n; ++m) rp[m] = refineSl3(rp[m], st.firstActive[m], st.lastActive[m], st.stop);
  };
  const auto classifierOf = [&](int m) -> const Classifier& { return classifiers_[std::size_t(m)]; };
  std::int64_t samples = 0;
  for (std::size_t p = 0; p < rays.due.size(); ++p) {
    if (!rays.due[p]) continue;
    const WalkState& st = rays.state[p];
    if (!st.done)
      throw std::logic_error("out-of-core rendering: a ray's samples were not all visited (block order or footprint)");
    image.pixels[p] = finishRayWith(n, fusion_, st.acc, settings_.compositing, classifierOf);
    samples += st.samples;
    if (bf) {
      rays.next[p] = t + 1;
      continue;
    }
    rays.next[p] = sp.first + std::min(st.next, sp.frames);
    if (refine) refineRanges(p, st);
  }
  if (refine && !rays.probing.empty())
    for (std::size_t p = 0; p < rays.probing.size(); ++p)
      if (rays.probing[p] == 2) refineRanges(p, rays.probes[p]);
  rays.probing.clear();
  stats.samples = samples;
}

}  // namespace tvcast
